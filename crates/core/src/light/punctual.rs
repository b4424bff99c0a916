//! KHR_lights_punctual point and spot lights (delta positions) and directional lights (a delta
//! direction).

use super::environment::ENVIRONMENT_DISTANCE;
use super::LightSample;
use crate::animation::Motion;
use crate::math::{Rgb, Vec3};

#[derive(Clone, Debug)]
pub struct PunctualLight {
    pub name: String,
    pub intensity: Rgb,
    pub motion: Motion,
    /// (cos outer, cos inner) for spot lights.
    pub cone: Option<(f32, f32)>,
}

impl PunctualLight {
    /// The spot falloff of KHR_lights_punctual: smooth in cos θ between the outer and inner cone.
    pub fn falloff(&self, cos_theta: f32) -> f32 {
        match self.cone {
            None => 1.0,
            Some((cos_outer, cos_inner)) => {
                let scale = 1.0 / (cos_inner - cos_outer).max(1e-4);
                let a = ((cos_theta - cos_outer) * scale).clamp(0.0, 1.0);
                a * a
            }
        }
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
        let f = self.falloff((-wi).dot(axis));
        if f <= 0.0 {
            return None;
        }
        Some(LightSample { radiance: self.intensity * f / dist2, wi, dist, pdf: 1.0, delta: true, surface: None, p: pos, light: 0 })
    }

    /// Approximate emitted power, for light selection.
    pub fn power_scale(&self) -> f32 {
        match self.cone {
            None => 4.0 * std::f32::consts::PI,
            Some((co, ci)) => 2.0 * std::f32::consts::PI * (1.0 - 0.5 * (co + ci)),
        }
    }
}

/// A KHR_lights_punctual directional light: parallel light down its node's local −Z, with
/// `irradiance` (W/m², lux 1:1) on a surface facing it.
#[derive(Clone, Debug)]
pub struct DirectionalLight {
    pub name: String,
    pub irradiance: Rgb,
    pub motion: Motion,
}

impl DirectionalLight {
    /// The unit direction the light travels in at `time`.
    pub fn direction(&self, time: f64) -> Vec3 {
        self.motion.at(time).transform_vector3(-Vec3::Z).normalize_or_zero()
    }

    /// From any point the light arrives from one direction: the shadow ray runs to infinity
    /// (`dist` infinite), the far point is only for path records.
    pub fn sample(&self, p: Vec3, time: f64) -> Option<LightSample> {
        let wi = -self.direction(time);
        if wi == Vec3::ZERO {
            return None;
        }
        Some(LightSample { radiance: self.irradiance, wi, dist: f32::INFINITY, pdf: 1.0, delta: true, surface: None, p: p + wi * ENVIRONMENT_DISTANCE, light: 0 })
    }
}
