//! KHR_materials_sheen over the opaque glTF model: the "Charlie" sheen lobe of Estevez and
//! Kulla (2017) layered on the base by albedo scaling, as the extension's implementation notes
//! and the Khronos sample viewer define it:
//!
//! ```text
//! sheened  = sheenColor · D(h) · V(wo, wi) + base · scaling
//! D(h)     = (2 + 1/α) · sin(θh)^(1/α) / (2π)                     α = sheenRoughness²
//! V        = 1 / ((1 + Λ(cos θo) + Λ(cos θi)) · 4 cos θo cos θi)  (Λ: the paper's fit)
//! scaling  = min(1 − max(sheenColor) · E(cos θo), 1 − max(sheenColor) · E(cos θi)), ≥ 0
//! ```
//!
//! E(μ) is the sheen lobe's directional albedo with sheenColor 1, tabulated once per process
//! by quadrature of the same D·V (so the scaling is the lobe's own albedo, not a published
//! table's). α = sheenRoughness² follows the sample viewer (the extension's notes write α =
//! sheenRoughness); sheenRoughness below [`MIN_SHEEN_ROUGHNESS`] is taken as that value: lower,
//! the lobe is a spike a few hundredths of a degree wide at the horizon that no sampler finds.
//!
//! The lobe as specified is not energy conserving at grazing views for small sheen roughness
//! (E reaches about 2 for μ → 0 at sheenRoughness 0.1; E ≤ 1 for μ ≥ 0.1 at every roughness);
//! the scaling then clamps at 0 and the base is hidden there.
//!
//! The sheen lobe is sampled uniformly over the hemisphere (D·V·cos θi is flat enough that
//! this beats sampling D, whose mass sits at horizontal half vectors), chosen against the base
//! by their albedos. One-sided like the base: zero / `None` when `wo.z <= 0` or `wi.z <= 0`.

use std::f32::consts::PI;
use std::sync::OnceLock;

use rayon::prelude::*;

use super::bsdf::{smooth_reflection_sample, Bsdf, BsdfSample, Component, OpaqueBase, TransportMode};
use super::metallic_roughness::MetallicRoughness;
use crate::math::{max_component, Rgb, Vec2, Vec3};
use crate::sampling::{uniform_hemisphere, UNIFORM_HEMISPHERE_PDF};

/// The smallest sheen roughness the lobe uses.
pub const MIN_SHEEN_ROUGHNESS: f32 = 0.07;

/// The Charlie sheen lobe with sheenColor 1 at one roughness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CharlieSheen {
    /// sheenRoughness, clamped to [`MIN_SHEEN_ROUGHNESS`], 1].
    pub roughness: f32,
    alpha: f32,
}

impl CharlieSheen {
    pub fn new(roughness: f32) -> Self {
        let roughness = if roughness.is_finite() { roughness.clamp(MIN_SHEEN_ROUGHNESS, 1.0) } else { 1.0 };
        CharlieSheen { roughness, alpha: roughness * roughness }
    }

    /// The distribution of fibre normals at a half vector with cos θh = `cos_h`.
    #[inline]
    pub fn d(&self, cos_h: f32) -> f32 {
        let inv = 1.0 / self.alpha;
        let sin2 = (1.0 - cos_h * cos_h).max(0.0);
        (2.0 + inv) * sin2.powf(0.5 * inv) / (2.0 * PI)
    }

    /// Estevez and Kulla's fit of the shadowing term Λ at cos θ = `cos` (> 0).
    #[inline]
    pub fn lambda(&self, cos: f32) -> f32 {
        if cos < 0.5 {
            self.fit(cos).exp()
        } else {
            (2.0 * self.fit(0.5) - self.fit(1.0 - cos)).exp()
        }
    }

    #[inline]
    fn fit(&self, x: f32) -> f32 {
        let t = (1.0 - self.alpha) * (1.0 - self.alpha);
        let mix = |a: f32, b: f32| a + (b - a) * t;
        let (a, b, c, d, e) = (mix(21.5473, 25.3245), mix(3.82987, 3.32435), mix(0.19823, 0.16801), mix(-1.97760, -1.27393), mix(-4.32054, -4.85967));
        a / (1.0 + b * x.powf(c)) + d * x + e
    }

    /// D·V at (wo, wi), both above the surface: the lobe without its colour and cosine.
    #[inline]
    pub fn brdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let h = (wo + wi).normalize_or_zero();
        let v = 1.0 / ((1.0 + self.lambda(wo.z) + self.lambda(wi.z)) * 4.0 * wo.z * wi.z);
        self.d(h.z) * v
    }

    /// The lobe's directional albedo towards cos θ = `mu` (the tabulated E).
    #[inline]
    pub fn albedo(&self, mu: f32) -> f32 {
        albedo_table().lookup(mu, self.roughness)
    }
}

/// E(μ, roughness) on a grid: μ at (i/(N−1))³ (the albedo changes fastest at grazing), roughness
/// uniform over [`MIN_SHEEN_ROUGHNESS`], 1]; bilinear in between.
struct AlbedoTable {
    values: Vec<f32>,
}

const TABLE_MU: usize = 32;
const TABLE_ROUGHNESS: usize = 32;

fn albedo_table() -> &'static AlbedoTable {
    static TABLE: OnceLock<AlbedoTable> = OnceLock::new();
    TABLE.get_or_init(|| {
        let values = (0..TABLE_ROUGHNESS * TABLE_MU)
            .into_par_iter()
            .map(|k| {
                let (j, i) = (k / TABLE_MU, k % TABLE_MU);
                let roughness = MIN_SHEEN_ROUGHNESS + (1.0 - MIN_SHEEN_ROUGHNESS) * j as f32 / (TABLE_ROUGHNESS - 1) as f32;
                let mu = (i as f64 / (TABLE_MU - 1) as f64).powi(3).max(1e-5);
                directional_albedo(CharlieSheen::new(roughness), mu) as f32
            })
            .collect();
        AlbedoTable { values }
    })
}

impl AlbedoTable {
    fn lookup(&self, mu: f32, roughness: f32) -> f32 {
        let x = mu.clamp(0.0, 1.0).cbrt() * (TABLE_MU - 1) as f32;
        let y = ((roughness - MIN_SHEEN_ROUGHNESS) / (1.0 - MIN_SHEEN_ROUGHNESS)).clamp(0.0, 1.0) * (TABLE_ROUGHNESS - 1) as f32;
        let (i, j) = ((x as usize).min(TABLE_MU - 2), (y as usize).min(TABLE_ROUGHNESS - 2));
        let (fx, fy) = (x - i as f32, y - j as f32);
        let at = |j: usize, i: usize| self.values[j * TABLE_MU + i];
        let row = |j: usize| at(j, i) + (at(j, i + 1) - at(j, i)) * fx;
        row(j) + (row(j + 1) - row(j)) * fy
    }
}

/// ∫ D·V·cos θi dωi towards cos θo = `mu`, by the midpoint rule in t with cos θi = t² (the
/// lobe peaks at the horizon) and in φ over the half circle the lobe is symmetric about.
fn directional_albedo(lobe: CharlieSheen, mu: f64) -> f64 {
    const N_T: usize = 48;
    const N_PHI: usize = 24;
    let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt() as f32, 0.0, mu as f32);
    let mut sum = 0.0f64;
    for a in 0..N_T {
        let t = (a as f64 + 0.5) / N_T as f64;
        let (cos_i, dcos) = (t * t, 2.0 * t / N_T as f64);
        let sin_i = (1.0 - cos_i * cos_i).max(0.0).sqrt();
        for b in 0..N_PHI {
            let phi = (b as f64 + 0.5) / N_PHI as f64 * std::f64::consts::PI;
            let wi = Vec3::new((sin_i * phi.cos()) as f32, (sin_i * phi.sin()) as f32, cos_i as f32);
            sum += lobe.brdf(wo, wi) as f64 * cos_i * dcos;
        }
    }
    sum * 2.0 * std::f64::consts::PI / N_PHI as f64
}

/// The glTF metallic-roughness base under a sheen layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sheened {
    pub base: MetallicRoughness,
    /// sheenColor (× sheenColorTexture), each channel in [0, 1].
    pub color: Rgb,
    pub lobe: CharlieSheen,
}

impl Sheened {
    pub fn new(base: MetallicRoughness, color: Rgb, roughness: f32) -> Self {
        Sheened { base, color: color.clamp(Rgb::ZERO, Rgb::ONE), lobe: CharlieSheen::new(roughness) }
    }

    /// max(sheenColor) · E(`mu`): the share of light the sheen takes from the base at `mu`.
    #[inline]
    fn taken(&self, mu: f32) -> f32 {
        max_component(self.color) * self.lobe.albedo(mu)
    }

    /// What the base keeps of a path between cos θo and cos θi (the albedo scaling).
    #[inline]
    fn scaling(&self, taken_o: f32, mu_i: f32) -> f32 {
        (1.0 - taken_o.max(self.taken(mu_i))).max(0.0)
    }

    /// The probability of sampling the sheen lobe at `wo`: its albedo against the base's.
    #[inline]
    fn sheen_prob(&self, taken_o: f32, wo: Vec3) -> f32 {
        let base = (1.0 - taken_o).max(0.0) * self.base.albedo_hint(wo);
        if taken_o + base > 0.0 {
            taken_o / (taken_o + base)
        } else {
            0.0
        }
    }
}

impl Bsdf for Sheened {
    fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        self.color * self.lobe.brdf(wo, wi) + self.base.eval(wo, wi, mode) * self.scaling(self.taken(wo.z), wi.z)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let p = self.sheen_prob(self.taken(wo.z), wo);
        p * UNIFORM_HEMISPHERE_PDF + (1.0 - p) * self.base.pdf(wo, wi, mode)
    }

    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let taken_o = self.taken(wo.z);
        let p = self.sheen_prob(taken_o, wo);
        if u_lobe < p {
            return smooth_reflection_sample(self, wo, uniform_hemisphere(u), Component::GlossyReflection, mode);
        }
        // The rest of [0, 1) chooses among the base's lobes as the base alone would.
        let s = self.base.sample(wo, ((u_lobe - p) / (1.0 - p)).min(1.0 - f32::EPSILON), u, mode)?;
        if s.is_delta() {
            let pdf = s.pdf * (1.0 - p);
            let k = s.weight * s.pdf * self.scaling(taken_o, wo.z);
            return Some(BsdfSample { weight: k / pdf, pdf, ..s });
        }
        smooth_reflection_sample(self, wo, s.wi, s.component, mode)
    }

    fn has_smooth(&self) -> bool {
        true
    }

    fn propagate_specular(&self, c: Component, wo: Vec3, mode: TransportMode) -> Option<(Vec3, Rgb)> {
        let (wi, k) = self.base.propagate_specular(c, wo, mode)?;
        Some((wi, k * self.scaling(self.taken(wo.z), wo.z)))
    }
}

impl OpaqueBase for Sheened {
    fn albedo_hint(&self, wo: Vec3) -> f32 {
        let taken_o = self.taken(wo.z);
        taken_o + (1.0 - taken_o).max(0.0) * self.base.albedo_hint(wo)
    }

    fn is_delta(&self) -> bool {
        self.base.is_delta()
    }

    fn mirror(&self, wo: Vec3) -> (Rgb, f32) {
        let (k, p) = self.base.mirror(wo);
        let taken_o = self.taken(wo.z);
        (k * self.scaling(taken_o, wo.z), p * (1.0 - self.sheen_prob(taken_o, wo)))
    }
}
