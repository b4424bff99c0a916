//! Fresnel reflectance: the exact unpolarised dielectric equations (with total internal
//! reflection) and Schlick's approximation as the glTF metallic-roughness model uses it.

use crate::math::Rgb;

/// The result of [`fresnel_dielectric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricFresnel {
    /// Unpolarised reflectance F ∈ [0, 1] (1 under total internal reflection).
    pub reflectance: f32,
    /// |cos θt| of the refracted direction (0 under total internal reflection).
    pub cos_t: f32,
    /// The relative index actually used, η_t/η_i, where i is the side `cos_i` lies on: `eta`
    /// when `cos_i > 0`, `1/eta` when `cos_i < 0`. This is pbrt's `etap`.
    pub eta_ti: f32,
    /// Whether the incident direction is totally internally reflected.
    pub tir: bool,
}

/// Exact unpolarised Fresnel reflectance of a smooth dielectric interface.
///
/// `cos_i` is the cosine between the incident direction and the normal; `eta` = η_inside/η_outside
/// where "outside" is the side the normal points to. A negative `cos_i` means the direction lies
/// inside, and the interface is seen with the inverse index.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> DielectricFresnel {
    // f64 inside: near grazing and near the critical angle F is steep and 1 − sin²θt cancels.
    let mut cos_i = (cos_i as f64).clamp(-1.0, 1.0);
    let mut eta = eta as f64;
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    if eta == 1.0 {
        return DielectricFresnel { reflectance: 0.0, cos_t: cos_i as f32, eta_ti: 1.0, tir: false };
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return DielectricFresnel { reflectance: 1.0, cos_t: 0.0, eta_ti: eta as f32, tir: true };
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    // r_parallel uses η cos_i − cos_t, r_perpendicular cos_i − η cos_t (relative η = η_t/η_i).
    let r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let f = 0.5 * (r_parl * r_parl + r_perp * r_perp);
    DielectricFresnel { reflectance: f.clamp(0.0, 1.0) as f32, cos_t: cos_t as f32, eta_ti: eta as f32, tir: false }
}

/// Just the reflectance of [`fresnel_dielectric`].
#[inline]
pub fn fresnel_dielectric_f(cos_i: f32, eta: f32) -> f32 {
    fresnel_dielectric(cos_i, eta).reflectance
}

/// Reflectance at normal incidence of an interface with relative index `ior`: ((η−1)/(η+1))².
#[inline]
pub fn f0_from_ior(ior: f32) -> f32 {
    let r = (ior - 1.0) / (ior + 1.0);
    r * r
}

/// Schlick's approximation `f0 + (f90 − f0)(1 − c)^5` with c = |cos| (glTF uses |VdotH|).
#[inline]
pub fn schlick(f0: Rgb, f90: f32, cos: f32) -> Rgb {
    let m = (1.0 - cos.abs().min(1.0)).max(0.0);
    let m2 = m * m;
    let m5 = m2 * m2 * m;
    f0 + (Rgb::splat(f90) - f0) * m5
}

/// Scalar Schlick.
#[inline]
pub fn schlick_f(f0: f32, f90: f32, cos: f32) -> f32 {
    let m = (1.0 - cos.abs().min(1.0)).max(0.0);
    let m2 = m * m;
    f0 + (f90 - f0) * (m2 * m2 * m)
}

/// Reflectance and transmittance of a thin dielectric slab (two parallel interfaces, infinitely
/// many internal reflections summed, no absorption): pbrt-v4's ThinDielectricBxDF,
/// R' = R + T²R/(1 − R²), T' = 1 − R'.
pub fn thin_dielectric_rt(cos_i: f32, eta: f32) -> (f32, f32) {
    let r = fresnel_dielectric_f(cos_i.abs(), eta);
    if r >= 1.0 {
        return (1.0, 0.0);
    }
    let t = 1.0 - r;
    let r2 = r + t * t * r / (1.0 - r * r);
    (r2, 1.0 - r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Fresnel equations written independently: Snell's law for θt, then rs and rp with
    /// absolute indices n1 (incident side) and n2, in f64.
    fn fresnel_reference(theta_i: f64, n1: f64, n2: f64) -> f64 {
        let sin_t = n1 / n2 * theta_i.sin();
        if sin_t >= 1.0 {
            return 1.0;
        }
        let theta_t = sin_t.asin();
        let (ci, ct) = (theta_i.cos(), theta_t.cos());
        let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
        let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
        0.5 * (rs * rs + rp * rp)
    }

    #[test]
    fn fresnel_matches_snell_closed_form_both_sides() {
        for &eta in &[1.0001f32, 1.33, 1.5, 2.4, 0.7] {
            for k in 0..=400 {
                let theta = k as f64 / 400.0 * std::f64::consts::FRAC_PI_2 * 0.9999;
                let c = theta.cos() as f32;
                let theta = (c as f64).acos();
                // Outside looking in: n1 = 1, n2 = eta.
                let got = fresnel_dielectric(c, eta);
                let want = fresnel_reference(theta, 1.0, eta as f64);
                assert!((got.reflectance as f64 - want).abs() < 1e-6, "eta {eta} θ {theta}: {} vs {want}", got.reflectance);
                // Inside looking out (negative cosine): n1 = eta, n2 = 1.
                let got = fresnel_dielectric(-c, eta);
                let want = fresnel_reference(theta, eta as f64, 1.0);
                assert!((got.reflectance as f64 - want).abs() < 1e-6, "inside eta {eta} θ {theta}: {} vs {want}", got.reflectance);
                // cos_t by Snell's law.
                if !got.tir {
                    let sin_t = (eta as f64) * theta.sin();
                    assert!((got.cos_t as f64 - (1.0 - sin_t * sin_t).sqrt()).abs() < 1e-5);
                    assert!((got.eta_ti - 1.0 / eta).abs() < 1e-7);
                }
            }
        }
    }

    #[test]
    fn fresnel_normal_incidence() {
        for &eta in &[1.2f32, 1.5, 1.9, 3.0] {
            let want = ((eta - 1.0) / (eta + 1.0)).powi(2);
            assert!((fresnel_dielectric_f(1.0, eta) - want).abs() < 1e-7);
            assert!((fresnel_dielectric_f(-1.0, eta) - want).abs() < 1e-7);
            assert!((f0_from_ior(eta) - want).abs() < 1e-7);
        }
        assert_eq!(fresnel_dielectric_f(1.0, 1.0), 0.0);
        assert_eq!(fresnel_dielectric_f(0.3, 1.0), 0.0);
    }

    #[test]
    fn total_internal_reflection_beyond_critical_angle() {
        let eta = 1.5f32;
        let crit = (1.0 / eta as f64).asin();
        for k in 1..100 {
            let theta = crit + (std::f64::consts::FRAC_PI_2 - crit) * k as f64 / 100.0;
            let f = fresnel_dielectric(-(theta.cos() as f32), eta);
            assert!(f.tir && f.reflectance == 1.0 && f.cos_t == 0.0, "θ {theta}");
        }
        // Just inside the critical angle: not TIR, and reflectance rising towards 1.
        let f = fresnel_dielectric(-((crit - 1e-3).cos() as f32), eta);
        assert!(!f.tir && f.reflectance > 0.5 && f.reflectance < 1.0, "{f:?}");
        // From outside there is never TIR.
        assert!(!fresnel_dielectric(1e-4, eta).tir);
    }

    #[test]
    fn fresnel_is_symmetric_between_incident_and_transmitted_angle() {
        // F(θi, η) = F(θt, 1/η): the same interface seen from the other side.
        for &eta in &[1.33f32, 1.5, 2.0] {
            for k in 0..=200 {
                let theta = k as f32 / 200.0 * 1.55;
                let a = fresnel_dielectric(theta.cos(), eta);
                let b = fresnel_dielectric(a.cos_t, 1.0 / eta);
                // cos θt is rounded to f32 and F(θt, 1/η) is steep near the critical angle.
                let tol = if theta < 1.45 { 1e-5 } else { 2e-4 };
                assert!((a.reflectance - b.reflectance).abs() < tol, "eta {eta} θ {theta}: {} {}", a.reflectance, b.reflectance);
                let c = fresnel_dielectric(-a.cos_t, eta);
                assert!((a.reflectance - c.reflectance).abs() < tol);
            }
        }
    }

    #[test]
    fn schlick_endpoints() {
        let f0 = Rgb::new(0.04, 0.5, 1.0);
        assert_eq!(schlick(f0, 1.0, 1.0), f0);
        assert_eq!(schlick(f0, 1.0, 0.0), Rgb::ONE);
        assert_eq!(schlick(f0, 1.0, -1.0), f0);
        let c = 0.3f32;
        let want = 0.04 + 0.96 * (0.7f32).powi(5);
        assert!((schlick_f(0.04, 1.0, c) - want).abs() < 1e-7);
        assert!((schlick(f0, 1.0, c).x - want).abs() < 1e-7);
    }

    #[test]
    fn thin_slab_sums_internal_reflections() {
        for &eta in &[1.33f32, 1.5] {
            for k in 0..=50 {
                let c = k as f32 / 50.0;
                let r = fresnel_dielectric_f(c, eta) as f64;
                // Geometric series R + T²R Σ R^{2k}, written out.
                let t = 1.0 - r;
                let mut series = r;
                let mut term = t * t * r;
                for _ in 0..200 {
                    series += term;
                    term *= r * r;
                }
                let (rr, tt) = thin_dielectric_rt(c, eta);
                assert!((rr as f64 - series).abs() < 1e-5, "c {c}: {rr} vs {series}");
                assert!((rr + tt - 1.0).abs() < 1e-6);
                assert_eq!(thin_dielectric_rt(-c, eta), (rr, tt));
            }
        }
        // Normal incidence with η = 1.5: R = 0.04, R' = 2R/(1+R).
        let (r, _) = thin_dielectric_rt(1.0, 1.5);
        assert!((r - 0.08 / 1.04).abs() < 1e-6);
    }
}
