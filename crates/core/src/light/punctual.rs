//! KHR_lights_punctual point and spot lights (delta positions) and directional lights (a delta
//! direction). Their colour, intensity and spot cone may be animated (KHR_animation_pointer,
//! [`LightKeys`]); their position and direction follow their node.

use super::environment::ENVIRONMENT_DISTANCE;
use super::LightSample;
use crate::animation::{KeyedColor, Motion, Track};
use crate::math::{Rgb, Vec3};

/// The animated parameters of a punctual light, with the file's static values for those that
/// are not animated. Intensity is colour × intensity at the same time, as the extension defines
/// it; cone angles are clamped at every time the way the static ones are
/// (0 ≤ inner ≤ outer, 1e-4 ≤ outer ≤ π/2).
#[derive(Clone, Debug)]
pub struct LightKeys {
    /// Colour × intensity.
    pub intensity: KeyedColor,
    /// Spot cone angles in radians (inner, outer); unused for point and directional lights.
    pub cone: (f32, f32),
    pub inner_cone_keys: Option<Track<f32>>,
    pub outer_cone_keys: Option<Track<f32>>,
}

impl LightKeys {
    /// (cos outer, cos inner) at `time`.
    pub fn cone_at(&self, time: f64) -> (f32, f32) {
        let (inner, outer) = self.cone_angles_at(time);
        (outer.cos(), inner.cos())
    }

    /// Whether colour, intensity and cone are the same at every time in [a, b] (seconds).
    pub fn constant_over(&self, a: f64, b: f64) -> bool {
        let (ka, kb) = (a as f32, b as f32);
        self.intensity.constant_over(a, b)
            && self.inner_cone_keys.as_ref().is_none_or(|k| k.constant_over(ka, kb))
            && self.outer_cone_keys.as_ref().is_none_or(|k| k.constant_over(ka, kb))
    }

    /// The cone angles (inner, outer) at `time`, clamped.
    pub fn cone_angles_at(&self, time: f64) -> (f32, f32) {
        let t = time as f32;
        let inner = self.inner_cone_keys.as_ref().map_or(self.cone.0, |k| k.sample(t));
        let outer = self.outer_cone_keys.as_ref().map_or(self.cone.1, |k| k.sample(t));
        clamp_cone(inner, outer)
    }
}

/// The spot cone angles the extension allows, from any pair: 0 ≤ inner ≤ outer and
/// 1e-4 ≤ outer ≤ π/2 (radians).
pub fn clamp_cone(inner: f32, outer: f32) -> (f32, f32) {
    let outer = outer.clamp(1e-4, std::f32::consts::FRAC_PI_2);
    (inner.clamp(0.0, outer), outer)
}

/// The spot falloff of KHR_lights_punctual: smooth in cos θ between the outer and inner cone
/// ((cos outer, cos inner); None for a point light).
pub fn spot_falloff(cone: Option<(f32, f32)>, cos_theta: f32) -> f32 {
    match cone {
        None => 1.0,
        Some((cos_outer, cos_inner)) => {
            let scale = 1.0 / (cos_inner - cos_outer).max(1e-4);
            let a = ((cos_theta - cos_outer) * scale).clamp(0.0, 1.0);
            a * a
        }
    }
}

#[derive(Clone, Debug)]
pub struct PunctualLight {
    pub name: String,
    /// Colour × intensity when not animated.
    pub intensity: Rgb,
    pub motion: Motion,
    /// (cos outer, cos inner) for spot lights, when not animated.
    pub cone: Option<(f32, f32)>,
    pub keys: Option<Box<LightKeys>>,
}

impl PunctualLight {
    /// Radiant intensity (W/sr) along the axis at `time`.
    pub fn intensity_at(&self, time: f64) -> Rgb {
        self.keys.as_ref().map_or(self.intensity, |k| k.intensity.at(time))
    }

    /// (cos outer, cos inner) at `time` for a spot light, None for a point light.
    pub fn cone_at(&self, time: f64) -> Option<(f32, f32)> {
        match &self.keys {
            Some(k) if self.cone.is_some() => Some(k.cone_at(time)),
            _ => self.cone,
        }
    }

    /// The spot falloff at `time` for a direction making cos θ with the axis.
    pub fn falloff(&self, cos_theta: f32, time: f64) -> f32 {
        spot_falloff(self.cone_at(time), cos_theta)
    }

    pub fn position(&self, time: f64) -> Vec3 {
        self.motion.at(time).transform_point3(Vec3::ZERO)
    }

    pub fn sample(&self, p: Vec3, time: f64) -> Option<LightSample> {
        let m = self.motion.at(time);
        let pos = m.transform_point3(Vec3::ZERO);
        let d = pos - p;
        let dist2 = d.length_squared();
        if dist2 <= 0.0 {
            return None;
        }
        let dist = dist2.sqrt();
        let wi = d / dist;
        let axis = m.transform_vector3(-Vec3::Z).normalize();
        let f = self.falloff((-wi).dot(axis), time);
        if f <= 0.0 {
            return None;
        }
        Some(LightSample { radiance: self.intensity_at(time) * f / dist2, wi, dist, pdf: 1.0, delta: true, surface: None, p: pos, light: 0 })
    }

    /// Approximate emitted power over the whole animation, for light selection: with animated
    /// keys the peak intensity, and a sphere's solid angle for a cone that is animated too.
    pub fn selection_power(&self) -> f32 {
        let sphere = 4.0 * std::f32::consts::PI;
        let scale = match (self.cone, &self.keys) {
            (None, _) => sphere,
            (Some(cone), None) => spot_scale(cone),
            (Some(_), Some(k)) if k.inner_cone_keys.is_none() && k.outer_cone_keys.is_none() => spot_scale(k.cone_at(0.0)),
            (Some(_), Some(_)) => sphere,
        };
        super::LightSampler::power_of(self.keys.as_ref().map_or(self.intensity, |k| k.intensity.peak()), scale)
    }
}

/// ∫ falloff dω of a spot cone (cos outer, cos inner), approximately.
fn spot_scale((cos_outer, cos_inner): (f32, f32)) -> f32 {
    2.0 * std::f32::consts::PI * (1.0 - 0.5 * (cos_outer + cos_inner))
}

/// A KHR_lights_punctual directional light: parallel light down its node's local −Z, with
/// `irradiance` (W/m², lux 1:1) on a surface facing it.
#[derive(Clone, Debug)]
pub struct DirectionalLight {
    pub name: String,
    /// Colour × intensity when not animated.
    pub irradiance: Rgb,
    pub motion: Motion,
    pub keys: Option<Box<LightKeys>>,
}

impl DirectionalLight {
    /// The unit direction the light travels in at `time`.
    pub fn direction(&self, time: f64) -> Vec3 {
        self.motion.at(time).transform_vector3(-Vec3::Z).normalize_or_zero()
    }

    /// Irradiance (W/m²) on a surface facing the light at `time`.
    pub fn irradiance_at(&self, time: f64) -> Rgb {
        self.keys.as_ref().map_or(self.irradiance, |k| k.intensity.at(time))
    }

    /// Irradiance over the whole animation, for light selection (the peak when animated).
    pub fn peak_irradiance(&self) -> Rgb {
        self.keys.as_ref().map_or(self.irradiance, |k| k.intensity.peak())
    }

    /// From any point the light arrives from one direction: the shadow ray runs to infinity
    /// (`dist` infinite), the far point is only for path records.
    pub fn sample(&self, p: Vec3, time: f64) -> Option<LightSample> {
        let wi = -self.direction(time);
        if wi == Vec3::ZERO {
            return None;
        }
        Some(LightSample { radiance: self.irradiance_at(time), wi, dist: f32::INFINITY, pdf: 1.0, delta: true, surface: None, p: p + wi * ENVIRONMENT_DISTANCE, light: 0 })
    }
}
