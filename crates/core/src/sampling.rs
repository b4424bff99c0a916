//! Warps from uniform numbers to distributions, and discrete / piecewise-constant distributions.

use crate::math::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, FRAC_PI_4, PI};
use std::hint::select_unpredictable;

/// Concentric map of the square onto the unit disk (Shirley–Chiu). The octant tests pick with
/// `select_unpredictable`: they are coin flips, which branches mispredict half the time.
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let o = u * 2.0 - Vec2::ONE;
    let x_major = o.x.abs() > o.y.abs();
    let (r, minor) = select_unpredictable(x_major, (o.x, o.y), (o.y, o.x));
    let angle = FRAC_PI_4 * (minor / r);
    // θ = angle (x major) or π/2 − angle, whose cosine and sine are angle's sine and cosine.
    let (sin, cos) = sin_cos_octant(angle);
    let (cos_theta, sin_theta) = select_unpredictable(x_major, (cos, sin), (sin, cos));
    // The centre (0/0 above) is chosen last rather than returned early, so that loops over many
    // samples have no branch here and vectorize.
    let centre = (o.x == 0.0) & (o.y == 0.0);
    Vec2::new(if centre { 0.0 } else { r * cos_theta }, if centre { 0.0 } else { r * sin_theta })
}

/// sin x and cos x for |x| ≤ π/4, within 2 ulp: Taylor polynomials to x⁹ and x⁸, whose
/// truncation there is below f32 rounding. Used instead of the C library's `sincosf` because it
/// is a fraction of its cost inline, and gives the same numbers whatever library a machine has.
#[inline]
fn sin_cos_octant(x: f32) -> (f32, f32) {
    let x2 = x * x;
    let sin = x + x * x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0))));
    let cos = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0))));
    (sin, cos)
}

pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = concentric_disk(u);
    let z = (1.0 - d.x * d.x - d.y * d.y).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

pub fn uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub const UNIFORM_HEMISPHERE_PDF: f32 = 1.0 / (2.0 * PI);

pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub const UNIFORM_SPHERE_PDF: f32 = 1.0 / (4.0 * PI);

/// A direction uniform in the cone of directions within angle acos(cos_max) of +Z.
pub fn uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let z = 1.0 - u.x * (1.0 - cos_max);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

/// Uniform barycentrics (b1, b2) on a triangle (Heitz's low-distortion map, area preserving).
pub fn uniform_triangle(u: Vec2) -> (f32, f32) {
    let (b0, b1) = select_unpredictable(u.x < u.y, (u.x / 2.0, u.y - u.x / 2.0), (u.x - u.y / 2.0, u.y / 2.0));
    (b1, 1.0 - b0 - b1)
}

/// Power heuristic with β = 2 (Veach).
#[inline]
pub fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    // Every value computed, then chosen: without branches, loops over many paths vectorize it.
    let a = pdf_a * pdf_a;
    let b = pdf_b * pdf_b;
    let ratio = a / (a + b);
    let w = if a + b == 0.0 { 0.0 } else { ratio };
    if pdf_a.is_infinite() {
        1.0
    } else {
        w
    }
}

/// A discrete distribution by cumulative sums.
#[derive(Clone, Debug, Default)]
pub struct Distribution1D {
    pub weights: Vec<f32>,
    /// Everything `sample` reads about a bin in one place: one slice, one bounds check.
    bins: Vec<Bin>,
    pub total: f64,
}

#[derive(Clone, Copy, Debug, Default)]
struct Bin {
    /// Cumulative weight before the bin, and the bin's own (the difference of the cumulative
    /// sums, so remapping is exact at bin edges).
    start: f64,
    width: f64,
    /// weight / total, kept because light sampling asks for it at every vertex.
    pmf: f32,
}

impl Distribution1D {
    pub fn new(weights: Vec<f32>) -> Self {
        let mut acc = 0.0f64;
        let mut bins: Vec<Bin> = weights
            .iter()
            .map(|&w| {
                let start = acc;
                acc += w.max(0.0) as f64;
                Bin { start, width: acc - start, pmf: 0.0 }
            })
            .collect();
        for (b, &w) in bins.iter_mut().zip(&weights) {
            b.pmf = if acc > 0.0 { (w.max(0.0) as f64 / acc) as f32 } else { 0.0 };
        }
        Distribution1D { weights, bins, total: acc }
    }

    pub fn len(&self) -> usize {
        self.weights.len()
    }
    pub fn is_empty(&self) -> bool {
        self.total <= 0.0
    }

    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.bins[i].pmf
    }

    /// Picks an index with probability proportional to its weight; also returns the pmf and the
    /// uniform number remapped to [0, 1) inside the chosen bin (so it can be reused).
    ///
    /// The bin is the last one starting at or below u·total. For u in [0, 1) that bin has
    /// positive width (a zero-width bin shares its start with the next one), so zero-weight
    /// bins are never chosen; u < 0 (or NaN) is taken as 0, which picks the first positive bin.
    #[inline]
    pub fn sample(&self, u: f32) -> (usize, f32, f32) {
        let bins = &self.bins[..];
        if bins.len() == 1 {
            return (0, bins[0].pmf, u);
        }
        let target = (u as f64 * self.total).max(0.0);
        let i = bins.partition_point(|b| b.start <= target).saturating_sub(1);
        let b = bins[i];
        let rem = if b.width > 0.0 { ((target - b.start) / b.width).clamp(0.0, 0.999_999_94) as f32 } else { 0.0 };
        (i, b.pmf, rem)
    }
}

/// A piecewise-constant density on [0,1]² (rows = v, columns = u), sampled marginal-then-conditional.
#[derive(Clone, Debug, Default)]
pub struct Distribution2D {
    pub width: usize,
    pub height: usize,
    rows: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    pub fn new(values: &[f32], width: usize, height: usize) -> Self {
        let rows: Vec<Distribution1D> = (0..height).map(|y| Distribution1D::new(values[y * width..(y + 1) * width].to_vec())).collect();
        let marginal = Distribution1D::new(rows.iter().map(|r| r.total as f32).collect());
        Distribution2D { width, height, rows, marginal }
    }

    /// A point in [0,1)² and its density with respect to area on the unit square.
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (y, _, ry) = self.marginal.sample(u.y);
        let (x, _, rx) = self.rows[y].sample(u.x);
        let p = Vec2::new((x as f32 + rx) / self.width as f32, (y as f32 + ry) / self.height as f32);
        (p, self.pdf(p))
    }

    pub fn pdf(&self, p: Vec2) -> f32 {
        if self.marginal.total <= 0.0 {
            return 0.0;
        }
        let x = ((p.x * self.width as f32) as usize).min(self.width - 1);
        let y = ((p.y * self.height as f32) as usize).min(self.height - 1);
        let mean = self.marginal.total / (self.width * self.height) as f64;
        (self.rows[y].weights[x].max(0.0) as f64 / mean) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SequentialRng;

    /// The plain search over cumulative sums (with a skip of zero-weight bins) that `sample`
    /// must agree with bit for bit.
    fn reference_sample(weights: &[f32], u: f32) -> (usize, f32) {
        let mut cdf = vec![0.0f64];
        for &w in weights {
            cdf.push(cdf.last().unwrap() + w.max(0.0) as f64);
        }
        let target = u as f64 * cdf[weights.len()];
        let mut i = cdf.partition_point(|&c| c <= target).saturating_sub(1).min(weights.len() - 1);
        while weights[i] <= 0.0 && i + 1 < weights.len() {
            i += 1;
        }
        let w = cdf[i + 1] - cdf[i];
        (i, if w > 0.0 { ((target - cdf[i]) / w).clamp(0.0, 0.999_999_94) as f32 } else { 0.0 })
    }

    #[test]
    fn octant_sine_and_cosine_are_within_two_ulp() {
        let n = 100_000;
        for i in 0..=n {
            let x = (i as f32 / n as f32 * 2.0 - 1.0) * FRAC_PI_4;
            let (s, c) = sin_cos_octant(x);
            let (es, ec) = (x as f64).sin_cos();
            // 2 ulp of values up to 1 (sin) and down to cos(π/4) ≈ 0.71 (cos).
            assert!((s as f64 - es).abs() <= 2.0 * f32::EPSILON as f64 * es.abs().max(0.0625), "sin({x}) = {s}, not {es}");
            assert!((c as f64 - ec).abs() <= 1.2e-7, "cos({x}) = {c}, not {ec}");
        }
    }

    #[test]
    fn sample_agrees_with_the_cumulative_search() {
        let mut rng = SequentialRng::new(11);
        for n in [2usize, 3, 5, 8, 9, 40] {
            for _ in 0..50 {
                // Zero weights at the ends and inside, and widely spread ones.
                let weights: Vec<f32> = (0..n).map(|_| if rng.next_f32() < 0.3 { 0.0 } else { rng.next_f32().powi(4) * 10.0 }).collect();
                let d = Distribution1D::new(weights.clone());
                if d.is_empty() {
                    continue;
                }
                let edges = (0..n).map(|i| (d.bins[i].start / d.total) as f32).filter(|&u| u < 1.0);
                for u in (0..200).map(|_| rng.next_f32()).chain(edges).chain([0.0, 1.0 - f32::EPSILON / 2.0]) {
                    let (i, pmf, rem) = d.sample(u);
                    assert_eq!((i, rem), reference_sample(&weights, u), "weights {weights:?} u {u}");
                    assert!(weights[i] > 0.0 && pmf == d.pmf(i));
                }
            }
        }
    }
}
