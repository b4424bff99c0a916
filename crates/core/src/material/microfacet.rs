//! The GGX (Trowbridge–Reitz) microfacet distribution, isotropic ([`Ggx`]) or with its own α
//! along x and y ([`AnisotropicGgx`], KHR_materials_anisotropy): D, Smith's Λ, G1 and the
//! height-correlated G2, and visible-normal sampling (Heitz 2018, "Sampling the GGX
//! Distribution of Visible Normals") with its density. The two are separate types so the
//! isotropic one, in every rough material, does no arithmetic for a second α.
//!
//! α = roughness² (glTF); rough lobes clamp α to at least [`MIN_ALPHA`]. Roughness exactly 0 is a
//! delta lobe and never reaches this module.

use crate::math::{Vec2, Vec3};
use std::f32::consts::PI;

/// Smallest α a rough lobe uses (f32 keeps D = 1/(πα²) and the half vector well conditioned).
pub const MIN_ALPHA: f32 = 1e-3;

/// α from glTF roughness for a rough (non-delta) lobe: roughness², clamped to [`MIN_ALPHA`], 1].
#[inline]
pub fn alpha_from_roughness(roughness: f32) -> f32 {
    (roughness * roughness).clamp(MIN_ALPHA, 1.0)
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ggx {
    pub alpha: f32,
}

/// A microfacet distribution: D and Λ and visible-normal sampling, the rest derived from them.
pub trait Microfacet: Copy {
    /// Normal distribution D(m) for a unit microfacet normal m (zero below the surface).
    fn d(&self, m: Vec3) -> f32;

    /// Smith's Λ(w) (depends only on w up to its sign).
    fn lambda(&self, w: Vec3) -> f32;

    /// Samples a visible microfacet normal (upper hemisphere) as seen from `w` (flipped to the
    /// upper side if below). Heitz 2018.
    fn sample_visible(&self, w: Vec3, u: Vec2) -> Vec3;

    #[inline]
    fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// Height-correlated masking-shadowing G2(wo, wi) = 1 / (1 + Λ(wo) + Λ(wi)).
    #[inline]
    fn g2(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
    }

    /// Density of visible normals from `w`: D_w(m) = G1(w) max(0, w·m) D(m) / |cos θ_w|,
    /// with w taken on the upper side (w and −w see the same normals flipped).
    #[inline]
    fn visible_pdf(&self, w: Vec3, m: Vec3) -> f32 {
        let w = if w.z < 0.0 { -w } else { w };
        if w.z == 0.0 {
            return 0.0;
        }
        let wm = w.dot(m);
        if wm <= 0.0 {
            return 0.0;
        }
        self.g1(w) * wm * self.d(m) / w.z
    }

    /// Density of the reflected direction `wi` when m is sampled with `sample_visible(wo)` and
    /// wi = reflect(wo, m): D_wo(m) / (4 |wo·m|).
    #[inline]
    fn reflection_pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let h = wo + wi;
        if h.length_squared() == 0.0 {
            return 0.0;
        }
        let mut h = h.normalize();
        if h.z < 0.0 {
            h = -h;
        }
        let c = wo.dot(h).abs();
        if c == 0.0 {
            return 0.0;
        }
        self.visible_pdf(wo, h) / (4.0 * c)
    }

    /// D·G2 / (4 |cos θo| |cos θi|) for wo, wi on the same side (the glTF `specular_brdf`
    /// without Fresnel).
    #[inline]
    fn specular_brdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let h = wo + wi;
        if h.length_squared() == 0.0 || wo.z == 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        let mut h = h.normalize();
        if h.z < 0.0 {
            h = -h;
        }
        self.d(h) * self.g2(wo, wi) / (4.0 * wo.z.abs() * wi.z.abs())
    }
}

impl Ggx {
    pub fn new(alpha: f32) -> Self {
        Ggx { alpha: alpha.clamp(MIN_ALPHA, 1.0) }
    }
}

impl Microfacet for Ggx {
    #[inline]
    fn d(&self, m: Vec3) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        let a2 = self.alpha * self.alpha;
        // α² / (π (sin²θ + α² cos²θ)²): no cancellation near the pole.
        let t = m.x * m.x + m.y * m.y + a2 * m.z * m.z;
        a2 / (PI * t * t)
    }

    #[inline]
    fn lambda(&self, w: Vec3) -> f32 {
        let z2 = w.z * w.z;
        if z2 == 0.0 {
            return f32::INFINITY;
        }
        let tan2 = (w.x * w.x + w.y * w.y) / z2;
        0.5 * ((1.0 + self.alpha * self.alpha * tan2).sqrt() - 1.0)
    }

    fn sample_visible(&self, w: Vec3, u: Vec2) -> Vec3 {
        sample_visible_stretched(self.alpha, self.alpha, w, u)
    }
}

/// GGX with α_x along the local x axis and α_y along y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnisotropicGgx {
    pub alpha_x: f32,
    pub alpha_y: f32,
}

impl AnisotropicGgx {
    /// Each α clamped like [`Ggx::new`]'s.
    pub fn new(alpha_x: f32, alpha_y: f32) -> Self {
        AnisotropicGgx { alpha_x: alpha_x.clamp(MIN_ALPHA, 1.0), alpha_y: alpha_y.clamp(MIN_ALPHA, 1.0) }
    }
}

impl Microfacet for AnisotropicGgx {
    #[inline]
    fn d(&self, m: Vec3) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        let (ax, ay) = (self.alpha_x, self.alpha_y);
        // 1 / (π α_x α_y (x²/α_x² + y²/α_y² + z²)²), written as α_x α_y / (π t²) with
        // t = x² α_y/α_x + y² α_x/α_y + α_x α_y z² (the isotropic form at α_x = α_y).
        let t = m.x * m.x * (ay / ax) + m.y * m.y * (ax / ay) + ax * ay * m.z * m.z;
        ax * ay / (PI * t * t)
    }

    #[inline]
    fn lambda(&self, w: Vec3) -> f32 {
        let z2 = w.z * w.z;
        if z2 == 0.0 {
            return f32::INFINITY;
        }
        let a2_tan2 = (self.alpha_x * self.alpha_x * w.x * w.x + self.alpha_y * self.alpha_y * w.y * w.y) / z2;
        0.5 * ((1.0 + a2_tan2).sqrt() - 1.0)
    }

    fn sample_visible(&self, w: Vec3, u: Vec2) -> Vec3 {
        sample_visible_stretched(self.alpha_x, self.alpha_y, w, u)
    }
}

/// Heitz 2018: stretch `w` by (α_x, α_y), sample the visible hemisphere, unstretch.
#[inline(always)]
fn sample_visible_stretched(ax: f32, ay: f32, w: Vec3, u: Vec2) -> Vec3 {
    let w = if w.z < 0.0 { -w } else { w };
    // Stretch to the hemisphere configuration.
    let vh = Vec3::new(ax * w.x, ay * w.y, w.z).normalize();
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 { Vec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt() } else { Vec3::X };
    let t2 = vh.cross(t1);
    // A point on the projected half disk.
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let p1 = r * phi.cos();
    let mut p2 = r * phi.sin();
    let s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    // Unstretch.
    Vec3::new(ax * nh.x, ay * nh.y, nh.z.max(1e-7)).normalize()
}

/// Mirror reflection of `w` about the unit normal `m`.
#[inline]
pub fn reflect_about(w: Vec3, m: Vec3) -> Vec3 {
    m * (2.0 * w.dot(m)) - w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SequentialRng;

    /// ∫ D(m) cos θm dωm = 1 (projected-area normalisation), by quadrature in θ.
    #[test]
    fn d_is_normalised_and_g1_projects() {
        for &alpha in &[0.04f32, 0.1, 0.25, 0.5, 1.0] {
            let g = Ggx::new(alpha);
            let n = 200_000;
            let mut s = 0.0f64;
            // Integrate in t = tan θ mapped to [0,1): θ = atan(t/(1−t)) for a smooth peak at 0.
            for k in 0..n {
                let x = (k as f64 + 0.5) / n as f64;
                let th = (x * std::f64::consts::FRAC_PI_2) as f32;
                let m = Vec3::new(th.sin(), 0.0, th.cos());
                s += g.d(m) as f64 * (th.cos() * th.sin()) as f64 * 2.0 * std::f64::consts::PI * std::f64::consts::FRAC_PI_2 / n as f64;
            }
            assert!((s - 1.0).abs() < 2e-3, "alpha {alpha}: {s}");
            // ∫ D(m) max(0, w·m) dωm = cos θ_w / G1(w) — the visible normals integrate to 1.
            let w = Vec3::new(0.8f32.sin(), 0.0, 0.8f32.cos());
            let mut rng = SequentialRng::new(3);
            let mut acc = 0.0f64;
            let ns = 400_000;
            for _ in 0..ns {
                let m = crate::sampling::cosine_hemisphere(Vec2::new(rng.next_f32(), rng.next_f32()));
                // Importance by cos θm: estimator D(m) max(0,w·m) / (cos θm / π).
                if m.z > 0.0 {
                    acc += (g.d(m) * w.dot(m).max(0.0) * PI / m.z) as f64;
                }
            }
            let est = acc / ns as f64;
            if alpha >= 0.25 {
                assert!((est - (w.z / g.g1(w)) as f64).abs() < 0.02, "alpha {alpha}: {est} vs {}", w.z / g.g1(w));
            }
        }
    }

    #[test]
    fn visible_normals_point_towards_the_viewer() {
        let mut rng = SequentialRng::new(11);
        for &alpha in &[0.01f32, 0.3, 1.0] {
            let g = Ggx::new(alpha);
            for _ in 0..20_000 {
                let wo = crate::sampling::uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
                let m = g.sample_visible(wo, Vec2::new(rng.next_f32(), rng.next_f32()));
                assert!((m.length() - 1.0).abs() < 1e-4 && m.z > 0.0);
                let wup = if wo.z < 0.0 { -wo } else { wo };
                assert!(wup.dot(m) >= -1e-4, "alpha {alpha} wo {wo} m {m}");
            }
        }
    }
}
