//! Environment light: constant radiance or an importance-sampled equirectangular map.
//!
//! Map convention (glTF world, +Y up): the image's top row is +Y; u = 0.5 + atan2(x, −z)/(2π),
//! so the image centre looks down −Z. `rotation` turns the map about +Y (degrees, counter-clockwise
//! seen from above).

use super::LightSample;
use crate::math::{Rgb, Vec2, Vec3};
use crate::sampling::{uniform_sphere, Distribution2D, UNIFORM_SPHERE_PDF};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub enum Environment {
    Constant(Rgb),
    /// Shared: a scene frozen over a shutter keeps its parent's map.
    Map(std::sync::Arc<EnvironmentMap>),
}

#[derive(Clone, Debug)]
pub struct EnvironmentMap {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<Rgb>,
    pub rotation_rad: f32,
    dist: Distribution2D,
}

/// The distance used for the environment's shadow rays ("far away").
pub const ENVIRONMENT_DISTANCE: f32 = 1e30;

impl EnvironmentMap {
    pub fn new(width: usize, height: usize, texels: Vec<Rgb>, rotation_deg: f32) -> Self {
        // Weight by sin θ so the density is uniform in solid angle where the map is uniform.
        let weights: Vec<f32> = (0..height)
            .flat_map(|y| {
                let s = (PI * (y as f32 + 0.5) / height as f32).sin();
                let row = &texels[y * width..(y + 1) * width];
                row.iter().map(move |c| crate::math::luminance(*c).max(0.0) * s).collect::<Vec<_>>()
            })
            .collect();
        EnvironmentMap { width, height, texels, rotation_rad: rotation_deg.to_radians(), dist: Distribution2D::new(&weights, width, height) }
    }

    fn to_uv(&self, d: Vec3) -> Vec2 {
        let (s, c) = self.rotation_rad.sin_cos();
        // Undo the map's rotation about +Y.
        let x = c * d.x - s * d.z;
        let z = s * d.x + c * d.z;
        let u = 0.5 + x.atan2(-z) / (2.0 * PI);
        let v = d.y.clamp(-1.0, 1.0).acos() / PI;
        Vec2::new(u.rem_euclid(1.0), v)
    }

    fn from_uv(&self, uv: Vec2) -> Vec3 {
        let phi = (uv.x - 0.5) * 2.0 * PI;
        let theta = uv.y * PI;
        let (st, ct) = theta.sin_cos();
        let x = st * phi.sin();
        let z = -st * phi.cos();
        let (s, c) = self.rotation_rad.sin_cos();
        Vec3::new(c * x + s * z, ct, -s * x + c * z)
    }

    fn lookup(&self, uv: Vec2) -> Rgb {
        let x = ((uv.x * self.width as f32) as usize).min(self.width - 1);
        let y = ((uv.y * self.height as f32) as usize).min(self.height - 1);
        self.texels[y * self.width + x]
    }
}

impl Environment {
    pub fn map(width: usize, height: usize, texels: Vec<Rgb>, rotation_deg: f32) -> Self {
        Environment::Map(std::sync::Arc::new(EnvironmentMap::new(width, height, texels, rotation_deg)))
    }

    /// Radiance arriving from direction `d` (unit, pointing away from the scene).
    pub fn radiance(&self, d: Vec3) -> Rgb {
        match self {
            Environment::Constant(c) => *c,
            Environment::Map(m) => m.lookup(m.to_uv(d)),
        }
    }

    /// Solid-angle density of `sample` choosing direction `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        match self {
            Environment::Constant(_) => UNIFORM_SPHERE_PDF,
            Environment::Map(m) => {
                let uv = m.to_uv(d);
                let sin_t = (1.0 - d.y * d.y).max(0.0).sqrt();
                if sin_t <= 0.0 {
                    return 0.0;
                }
                m.dist.pdf(uv) / (2.0 * PI * PI * sin_t)
            }
        }
    }

    pub fn sample(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        let (wi, pdf) = match self {
            Environment::Constant(_) => (uniform_sphere(u), UNIFORM_SPHERE_PDF),
            Environment::Map(m) => {
                let (uv, _) = m.dist.sample(u);
                let wi = m.from_uv(uv);
                (wi, self.pdf(wi))
            }
        };
        if pdf <= 0.0 {
            return None;
        }
        Some(LightSample {
            radiance: self.radiance(wi),
            wi,
            dist: ENVIRONMENT_DISTANCE,
            pdf,
            delta: false,
            surface: None,
            p: p + wi * ENVIRONMENT_DISTANCE,
            light: 0,
        })
    }

    /// Mean radiance over the sphere (for light selection).
    pub fn mean_radiance(&self) -> Rgb {
        match self {
            Environment::Constant(c) => *c,
            Environment::Map(m) => {
                let mut acc = Rgb::ZERO;
                let mut wsum = 0.0;
                for y in 0..m.height {
                    let s = (PI * (y as f32 + 0.5) / m.height as f32).sin();
                    for x in 0..m.width {
                        acc += m.texels[y * m.width + x] * s;
                        wsum += s;
                    }
                }
                acc / wsum.max(1e-12)
            }
        }
    }
}
