//! Pearson χ² goodness-of-fit test for direction samplers against their claimed density
//! (test support, usable by the light-sampling tests too).
//!
//! The sphere is cut into `theta_bins` × `phi_bins` cells, equal in cos θ and in φ. Sampled
//! directions are counted per cell; the expected counts come from integrating the density over
//! each cell with nested adaptive Simpson quadrature (in θ and φ, so peaks near the poles are
//! resolved). Samples without a direction (failed, or delta lobes) go into one extra "null"
//! cell whose expected count is N(1 − ∫pdf). Cells expected below `min_expected` are pooled.
//! The statistic is compared with the χ² distribution through the regularised incomplete
//! gamma function; callers test at 1 % with Šidák's correction for the number of tests.

use crate::math::Vec3;
use crate::rng::SequentialRng;
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug)]
pub struct Chi2Config {
    pub theta_bins: usize,
    pub phi_bins: usize,
    pub samples: usize,
    pub seed: u64,
    pub min_expected: f64,
    /// Absolute tolerance of each cell's probability mass.
    pub tolerance: f64,
}

impl Default for Chi2Config {
    fn default() -> Self {
        Chi2Config { theta_bins: 10, phi_bins: 20, samples: 1_000_000, seed: 1, min_expected: 5.0, tolerance: 1e-7 }
    }
}

#[derive(Clone, Debug)]
pub struct Chi2Outcome {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// ∫ pdf over the sphere.
    pub integral: f64,
    pub observed: Vec<f64>,
    pub expected: Vec<f64>,
    pub null_observed: f64,
    pub null_expected: f64,
    /// Set when a cell with zero expected count received samples.
    pub impossible: Option<String>,
}

impl Chi2Outcome {
    pub fn passes(&self, level: f64) -> bool {
        self.impossible.is_none() && self.p_value >= level
    }

    /// A compact table of the worst cells, for failure messages.
    pub fn report(&self, cfg: &Chi2Config) -> String {
        let mut cells: Vec<(usize, f64, f64)> = (0..self.observed.len()).map(|i| (i, self.observed[i], self.expected[i])).collect();
        cells.sort_by(|a, b| {
            let da = (a.1 - a.2).powi(2) / a.2.max(1e-12);
            let db = (b.1 - b.2).powi(2) / b.2.max(1e-12);
            db.partial_cmp(&da).unwrap()
        });
        let mut s = format!(
            "χ² = {:.1}, dof = {}, p = {:.3e}, ∫pdf = {:.6}, null obs {} exp {:.1}{}\nworst cells (θ bin, φ bin: observed vs expected):",
            self.statistic,
            self.dof,
            self.p_value,
            self.integral,
            self.null_observed,
            self.null_expected,
            self.impossible.as_deref().map(|m| format!(", {m}")).unwrap_or_default()
        );
        for &(i, o, e) in cells.iter().take(8) {
            s += &format!(" ({}, {}: {} vs {:.1})", i / cfg.phi_bins, i % cfg.phi_bins, o, e);
        }
        s
    }
}

/// The cell of a direction: θ rows by cos θ from +1 (row 0) down to −1, φ columns from 0 to 2π.
pub fn cell_index(w: Vec3, cfg: &Chi2Config) -> usize {
    let w = w.as_dvec3().normalize();
    let z = w.z.clamp(-1.0, 1.0);
    let row = (((1.0 - z) * 0.5 * cfg.theta_bins as f64) as usize).min(cfg.theta_bins - 1);
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let col = ((phi / (2.0 * PI) * cfg.phi_bins as f64) as usize).min(cfg.phi_bins - 1);
    row * cfg.phi_bins + col
}

#[inline]
fn dir(theta: f64, phi: f64) -> Vec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new((st * cp) as f32, (st * sp) as f32, ct as f32)
}

fn simpson_rec<F: FnMut(f64) -> f64>(f: &mut F, a: f64, b: f64, fa: f64, fm: f64, fb: f64, whole: f64, eps: f64, depth: u32) -> f64 {
    let m = 0.5 * (a + b);
    let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
    let (flm, frm) = (f(lm), f(rm));
    let h = b - a;
    let left = h / 12.0 * (fa + 4.0 * flm + fm);
    let right = h / 12.0 * (fm + 4.0 * frm + fb);
    let delta = left + right - whole;
    // The relative floor stops refinement chasing f32 rounding noise of the integrand.
    if depth == 0 || delta.abs() <= 15.0 * eps || delta.abs() <= 1e-6 * (left + right).abs() {
        return left + right + delta / 15.0;
    }
    simpson_rec(f, a, m, fa, flm, fm, left, 0.5 * eps, depth - 1) + simpson_rec(f, m, b, fm, frm, fb, right, 0.5 * eps, depth - 1)
}

/// Adaptive Simpson quadrature of `f` over [a, b], starting from `pieces` equal intervals.
pub fn adaptive_simpson<F: FnMut(f64) -> f64>(mut f: F, a: f64, b: f64, eps: f64, pieces: usize, depth: u32) -> f64 {
    let mut total = 0.0;
    let h = (b - a) / pieces as f64;
    for k in 0..pieces {
        let (x0, x1) = (a + h * k as f64, if k + 1 == pieces { b } else { a + h * (k + 1) as f64 });
        let (f0, fm, f1) = (f(x0), f(0.5 * (x0 + x1)), f(x1));
        let whole = (x1 - x0) / 6.0 * (f0 + 4.0 * fm + f1);
        total += simpson_rec(&mut f, x0, x1, f0, fm, f1, whole, eps / pieces as f64, depth);
    }
    total
}

/// ∫ f over the cell (θ0..θ1) × (φ0..φ1) in solid angle.
pub fn integrate_cell<F: Fn(Vec3) -> f64>(f: &F, theta: (f64, f64), phi: (f64, f64), eps: f64) -> f64 {
    let inner_eps = eps / (theta.1 - theta.0).max(1e-6);
    adaptive_simpson(
        |th| {
            let s = th.sin();
            if s == 0.0 {
                return 0.0;
            }
            s * adaptive_simpson(|ph| f(dir(th, ph)), phi.0, phi.1, inner_eps, 4, 16)
        },
        theta.0,
        theta.1,
        eps,
        6,
        16,
    )
}

/// The integral of `f` over every cell (row-major, as [`cell_index`]).
pub fn integrate_cells<F: Fn(Vec3) -> f64>(f: &F, cfg: &Chi2Config) -> Vec<f64> {
    let mut out = Vec::with_capacity(cfg.theta_bins * cfg.phi_bins);
    for row in 0..cfg.theta_bins {
        let z0 = 1.0 - 2.0 * row as f64 / cfg.theta_bins as f64;
        let z1 = 1.0 - 2.0 * (row + 1) as f64 / cfg.theta_bins as f64;
        let theta = (z0.clamp(-1.0, 1.0).acos(), z1.clamp(-1.0, 1.0).acos());
        for col in 0..cfg.phi_bins {
            let phi = (2.0 * PI * col as f64 / cfg.phi_bins as f64, 2.0 * PI * (col + 1) as f64 / cfg.phi_bins as f64);
            out.push(integrate_cell(f, theta, phi, cfg.tolerance));
        }
    }
    out
}

/// ∫ f over the sphere, by the cells of `cfg`.
pub fn integrate_sphere<F: Fn(Vec3) -> f64>(f: &F, cfg: &Chi2Config) -> f64 {
    integrate_cells(f, cfg).iter().sum()
}

/// Runs the test: `sample` draws one direction (or `None`: no density, e.g. a delta lobe or a
/// failed sample), `pdf` is the claimed solid-angle density of the non-`None` samples.
pub fn chi2_test<S, P>(cfg: &Chi2Config, mut sample: S, pdf: P) -> Chi2Outcome
where
    S: FnMut(&mut SequentialRng) -> Option<Vec3>,
    P: Fn(Vec3) -> f64,
{
    let n_cells = cfg.theta_bins * cfg.phi_bins;
    let mut observed = vec![0.0f64; n_cells];
    let mut null_observed = 0.0;
    let mut rng = SequentialRng::new(cfg.seed);
    for _ in 0..cfg.samples {
        match sample(&mut rng) {
            Some(w) if w.is_finite() && w.length_squared() > 0.0 => observed[cell_index(w, cfg)] += 1.0,
            Some(_) => null_observed += 1.0,
            None => null_observed += 1.0,
        }
    }
    let n = cfg.samples as f64;
    let mass = integrate_cells(&pdf, cfg);
    let integral: f64 = mass.iter().sum();
    let expected: Vec<f64> = mass.iter().map(|m| m * n).collect();
    let null_expected = (n - integral * n).max(0.0);

    let mut cells: Vec<(f64, f64)> = observed.iter().copied().zip(expected.iter().copied()).collect();
    cells.push((null_observed, null_expected));
    cells.sort_by(|a, b| a.1.partial_cmp(&b.1).unwrap());
    let mut impossible = None;
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    let mut stat = 0.0;
    let mut k = 0usize;
    let mut big: Vec<(f64, f64)> = Vec::new();
    for &(o, e) in &cells {
        if e <= 0.0 && o > 0.0 {
            impossible = Some(format!("{o} samples in a cell of zero density"));
        }
        if e < cfg.min_expected {
            pool_o += o;
            pool_e += e;
        } else {
            big.push((o, e));
        }
    }
    if pool_e > 0.0 || pool_o > 0.0 {
        if pool_e >= cfg.min_expected || big.is_empty() {
            big.push((pool_o, pool_e));
        } else {
            // Merge the small pool into the smallest regular cell.
            big[0].0 += pool_o;
            big[0].1 += pool_e;
        }
    }
    for &(o, e) in &big {
        if e > 0.0 {
            stat += (o - e) * (o - e) / e;
            k += 1;
        } else if o > 0.0 {
            impossible = Some(format!("{o} samples where ∫pdf = 0"));
        }
    }
    let dof = k.saturating_sub(1).max(1);
    let p_value = if impossible.is_some() { 0.0 } else { chi2_sf(stat, dof as f64) };
    Chi2Outcome { statistic: stat, dof, p_value, integral, observed, expected, null_observed, null_expected, impossible }
}

/// The per-test level that keeps the family-wise level at `alpha` over `n` independent tests.
pub fn sidak_level(alpha: f64, n: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / n.max(1) as f64)
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7).
pub fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised upper incomplete gamma Q(a, x) = Γ(a, x)/Γ(a).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let front = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        // Series for P.
        let mut ap = a;
        let mut del = 1.0 / a;
        let mut sum = del;
        for _ in 0..10_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        (1.0 - sum * front).max(0.0)
    } else {
        // Continued fraction for Q (modified Lentz).
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (front * h).clamp(0.0, 1.0)
    }
}

/// Survival function of the χ² distribution with `dof` degrees of freedom: P(X ≥ x).
pub fn chi2_sf(x: f64, dof: f64) -> f64 {
    gamma_q(0.5 * dof, 0.5 * x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;
    use crate::sampling::{cosine_hemisphere, uniform_sphere};

    #[test]
    fn chi2_distribution_known_values() {
        // dof 2: sf = exp(−x/2) exactly.
        for &x in &[0.1, 1.0, 5.0, 20.0, 60.0] {
            assert!((chi2_sf(x, 2.0) - (-x / 2.0f64).exp()).abs() < 1e-12, "x {x}");
        }
        // Tabulated 5 % and 1 % critical values.
        for &(x, k, p) in &[(3.841_458_8, 1.0, 0.05), (18.307_038, 10.0, 0.05), (23.209_251, 10.0, 0.01), (124.342_11, 100.0, 0.05)] {
            let got = chi2_sf(x, k);
            assert!((got - p).abs() < 2e-6 * p.max(0.01) / 0.01, "χ²({x}, {k}) = {got}, want {p}");
        }
        // Odd dof against direct quadrature of the density x^{k/2−1} e^{−x/2} / (2^{k/2} Γ(k/2)).
        for &k in &[3.0f64, 7.0, 41.0] {
            let norm = (0.5 * k) * 2.0f64.ln() + ln_gamma(0.5 * k);
            let dens = |x: f64| if x <= 0.0 { 0.0 } else { ((0.5 * k - 1.0) * x.ln() - 0.5 * x - norm).exp() };
            for &x in &[0.5 * k, k, 2.0 * k] {
                let tail = adaptive_simpson(dens, x, x + 60.0 + 10.0 * k, 1e-13, 64, 30);
                assert!((chi2_sf(x, k) - tail).abs() < 1e-9, "k {k} x {x}: {} vs {tail}", chi2_sf(x, k));
            }
        }
        assert!((ln_gamma(5.0) - 24.0f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-12);
        assert!((sidak_level(0.01, 1) - 0.01).abs() < 1e-15);
        assert!(sidak_level(0.01, 50) < 0.01 / 49.0 && sidak_level(0.01, 50) > 0.01 / 51.0);
    }

    #[test]
    fn quadrature_integrates_the_sphere() {
        let cfg = Chi2Config::default();
        let area = integrate_sphere(&|_w: Vec3| 1.0, &cfg);
        assert!((area - 4.0 * PI).abs() < 1e-7, "{area}");
        let cosine = integrate_sphere(&|w: Vec3| (w.z.max(0.0) as f64) / PI, &cfg);
        assert!((cosine - 1.0).abs() < 1e-7, "{cosine}");
    }

    /// The harness accepts a correct sampler and rejects slightly wrong ones.
    #[test]
    fn harness_accepts_correct_and_rejects_wrong_samplers() {
        let cfg = Chi2Config { samples: 500_000, ..Default::default() };
        let level = sidak_level(0.01, 4);
        let sample = |r: &mut SequentialRng| Some(cosine_hemisphere(Vec2::new(r.next_f32(), r.next_f32())));
        let good = chi2_test(&cfg, sample, |w| w.z.max(0.0) as f64 / PI);
        assert!(good.passes(level), "{}", good.report(&cfg));
        // Claimed density cos^1.1 (normalised): a 10 % exponent error must be detected.
        let bad = chi2_test(&cfg, sample, |w| (w.z.max(0.0) as f64).powf(1.1) * 2.1 / (2.0 * PI));
        assert!(!bad.passes(level), "{}", bad.report(&cfg));
        // A sampler that loses 1 % of its samples while claiming the full density.
        let lossy = chi2_test(&cfg, |r: &mut SequentialRng| if r.next_f32() < 0.01 { None } else { sample(r) }, |w| w.z.max(0.0) as f64 / PI);
        assert!(!lossy.passes(level), "{}", lossy.report(&cfg));
        // Samples outside the claimed support.
        let outside = chi2_test(&cfg, |r: &mut SequentialRng| Some(uniform_sphere(Vec2::new(r.next_f32(), r.next_f32()))), |w| w.z.max(0.0) as f64 / PI);
        assert!(!outside.passes(level), "{}", outside.report(&cfg));
    }
}
