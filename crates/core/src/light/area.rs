//! Emissive triangle meshes: uniform points by area at the query's time.

use super::selection::SampledArea;
use super::LightSample;
use crate::animation::{KeyedColor, Track};
use crate::geometry::{Accel, GeometricPoint, SurfacePoint};
use crate::material::{AlphaMask, Texture, TextureRef};
use crate::math::{Rgb, Vec2, Vec3};
use crate::sampling::{uniform_triangle, Distribution1D};

#[derive(Clone, Debug)]
pub struct AreaLight {
    pub instance: u32,
    /// emissiveFactor × strength, when not animated.
    pub radiance: Rgb,
    /// The same over time, when animated (KHR_animation_pointer).
    pub keys: Option<Box<KeyedColor>>,
    pub two_sided: bool,
    /// emissiveTexture (linear RGB after sRGB decoding), multiplying `radiance`. Points are still
    /// chosen by area: the estimate stays unbiased, only its variance depends on the texture.
    pub texture: Option<TextureRef>,
    /// The material's alphaMode MASK or BLEND. Light sampling finds at each point the fraction
    /// of its light that is there: none at cut-out points (rays pass through them), the
    /// coverage of a BLEND one (rays cross it with probability 1 − coverage). A ray that hits
    /// the surface found it there and sees all of its light.
    pub mask: Option<AlphaMask>,
    /// The mask's alpha over time, when animated (a fade).
    pub alpha_keys: Option<Box<Track<f32>>>,
    /// The world area over time, where it changes (an emitter scaled or deformed by the
    /// animation), for light selection.
    pub size: Option<Box<SampledArea>>,
    /// Triangles chosen by object-space area; the area-measure pdf uses the world area at time t.
    triangles: Distribution1D,
}

impl AreaLight {
    pub fn new(accel: &Accel, instance: u32, radiance: Rgb, two_sided: bool, texture: Option<TextureRef>) -> Self {
        let mesh = &accel.meshes[accel.instances[instance as usize].mesh];
        let areas = (0..mesh.triangle_count()).map(|i| mesh.triangle_area(i)).collect();
        AreaLight { instance, radiance, keys: None, two_sided, texture, mask: None, alpha_keys: None, size: None, triangles: Distribution1D::new(areas) }
    }

    /// emissiveFactor × strength at `time`.
    #[inline]
    pub fn radiance_at(&self, time: f64) -> Rgb {
        self.keys.as_ref().map_or(self.radiance, |k| k.at(time))
    }

    /// Emitted radiance leaving the surface towards `w` (unit, world), seen by a ray that hit
    /// it at `sp` (at the point's time).
    pub fn emitted(&self, sp: &SurfacePoint, w: Vec3, textures: &[Texture]) -> Rgb {
        if !(self.two_sided || w.dot(sp.ng) > 0.0) {
            return Rgb::ZERO;
        }
        self.emitted_at(sp.uv, textures, sp.time)
    }

    /// What light sampling finds the point `sp` emits towards `w`: `emitted` times the part of
    /// the surface that is there (see `mask`).
    pub fn emitted_there(&self, sp: &SurfacePoint, w: Vec3, textures: &[Texture]) -> Rgb {
        self.emitted(sp, w, textures) * self.coverage(sp.uv, textures, sp.time)
    }

    #[inline]
    fn coverage(&self, uv: Vec2, textures: &[Texture], time: f64) -> f32 {
        self.mask.map_or(1.0, |mask| mask.at(self.alpha_keys.as_deref(), time).covered(textures, uv))
    }

    /// Emitted radiance towards the front at texture coordinate `uv` and `time`.
    #[inline]
    fn emitted_at(&self, uv: Vec2, textures: &[Texture], time: f64) -> Rgb {
        let radiance = self.radiance_at(time);
        match self.texture.and_then(|t| t.texel(textures, uv)) {
            Some(texel) => radiance * texel.truncate(),
            None => radiance,
        }
    }

    /// World surface area at time t (for selection weights and tests).
    pub fn world_area(&self, accel: &Accel, time: f64) -> f32 {
        let mesh = &accel.meshes[accel.instances[self.instance as usize].mesh];
        (0..mesh.triangle_count()).map(|i| accel.pose_geometric(self.instance, i as u32, 0.3, 0.3, time).triangle_area).sum()
    }

    /// The world area over time, sampled between the keys of the instance's motion and
    /// deformation; `None` when it does not change.
    pub fn size_over_time(&self, accel: &Accel) -> Option<SampledArea> {
        let instance = &accel.instances[self.instance as usize];
        let deformation_keys = instance.deformation.iter().flat_map(|d| (0..d.key_count()).map(|k| d.key_time(k) as f32));
        let mut keys: Vec<f32> = instance.motion.key_times().iter().copied().chain(deformation_keys).collect();
        keys.sort_by(f32::total_cmp);
        SampledArea::new(keys, accel.meshes[instance.mesh].triangle_count(), |t| self.world_area(accel, t))
    }

    /// Area density (without light selection) of the point `sp` on this light.
    pub fn pdf_area(&self, _accel: &Accel, sp: &GeometricPoint) -> f32 {
        if sp.triangle_area <= 0.0 {
            return 0.0;
        }
        self.triangles.pmf(sp.prim as usize) / sp.triangle_area
    }

    #[inline]
    pub fn sample(&self, accel: &Accel, textures: &[Texture], p: Vec3, time: f64, u: Vec2) -> Option<LightSample> {
        let point = self.choose(accel, textures, time, u)?;
        let seen = point.seen_from(p);
        if !seen.valid {
            return None;
        }
        Some(LightSample { radiance: seen.radiance, wi: seen.wi, dist: seen.dist, pdf: seen.pdf, delta: false, surface: Some(point.sp), p: point.sp.p, light: 0 })
    }

    /// A triangle by area (and its probability) and uniform barycentrics on it.
    #[inline]
    pub fn choose_triangle(&self, u: Vec2) -> Option<(u32, f32, f32, f32)> {
        if self.triangles.is_empty() {
            return None;
        }
        let (tri, pmf, ux) = self.triangles.sample(u.x);
        let (b1, b2) = uniform_triangle(Vec2::new(ux, u.y));
        Some((tri as u32, pmf, b1, b2))
    }

    /// The first half of `sample`: a point by area, with what it emits towards its front.
    #[inline]
    pub fn choose(&self, accel: &Accel, textures: &[Texture], time: f64, u: Vec2) -> Option<AreaPoint> {
        let (tri, pmf, b1, b2) = self.choose_triangle(u)?;
        let sp = accel.pose_geometric(self.instance, tri, b1, b2, time);
        if sp.triangle_area <= 0.0 {
            return None;
        }
        let mut radiance = self.emitted_at(sp.uv, textures, time);
        if self.mask.is_some() {
            radiance *= self.coverage(sp.uv, textures, time);
        }
        Some(AreaPoint { sp, radiance, two_sided: self.two_sided, pdf_area: pmf / sp.triangle_area })
    }
}

/// A point chosen on an area light (`AreaLight::choose`), not yet seen from anywhere.
#[derive(Clone, Copy, Debug)]
pub struct AreaPoint {
    pub sp: GeometricPoint,
    /// What it emits towards its front.
    pub radiance: Rgb,
    pub two_sided: bool,
    /// Area density of the choice (without the light's selection).
    pub pdf_area: f32,
}

/// An area point seen from a reference point: the second half of `AreaLight::sample`.
#[derive(Clone, Copy, Debug)]
pub struct SeenPoint {
    pub wi: Vec3,
    pub dist: f32,
    pub radiance: Rgb,
    /// Solid-angle density (without the light's selection).
    pub pdf: f32,
    /// Whether there is a sample at all (not at the reference point, not seen edge-on).
    pub valid: bool,
}

impl AreaPoint {
    /// Computes every value and then chooses, without branches, so loops over many reference
    /// points vectorize it.
    #[inline(always)]
    pub fn seen_from(&self, p: Vec3) -> SeenPoint {
        seen_from(self.sp.p, self.sp.ng, self.radiance, self.two_sided, self.pdf_area, p)
    }
}

/// `AreaPoint::seen_from` on its values (what vector lanes hold).
#[inline(always)]
pub fn seen_from(light_p: Vec3, light_ng: Vec3, radiance: Rgb, two_sided: bool, pdf_area: f32, p: Vec3) -> SeenPoint {
    let d = light_p - p;
    let dist2 = d.length_squared();
    let dist = dist2.sqrt();
    let wi = d / dist;
    let cos = wi.dot(light_ng);
    // Towards the reference point, -wi: the cosine's negation, exactly.
    let lit = two_sided | (-cos > 0.0);
    let cos_l = cos.abs();
    let pdf = super::area_to_solid_angle(pdf_area, dist, cos_l);
    SeenPoint { wi, dist, radiance: if lit { radiance } else { Rgb::ZERO }, pdf, valid: (dist2 > 0.0) & (cos_l > 0.0) }
}
