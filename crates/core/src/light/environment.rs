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
        // The density is piecewise constant over the texel cells, proportional to the mean of the
        // bilinear radiance over each cell (so it is positive wherever the radiance is), times
        // sin θ so that it is uniform in solid angle where the map is uniform. Over a cell the
        // bilinear interpolant weighs the texel and its two neighbours along an axis by 1/8, 3/4
        // and 1/8 (the neighbours wrap in u and clamp at the poles, as `lookup` does).
        const SIDE: f32 = 0.125;
        const MIDDLE: f32 = 0.75;
        let lum: Vec<f32> = texels.iter().map(|c| crate::math::luminance(*c).max(0.0)).collect();
        // The kernel is separable: along v first (rows clamped), then along u (wrapped).
        let row = |y: usize| &lum[y * width..(y + 1) * width];
        let mut along_v = Vec::with_capacity(width * height);
        for y in 0..height {
            let (up, down) = (row(y.saturating_sub(1)), row((y + 1).min(height - 1)));
            along_v.extend((0..width).map(|x| SIDE * up[x] + MIDDLE * row(y)[x] + SIDE * down[x]));
        }
        let mut weights = Vec::with_capacity(width * height);
        for (y, blurred) in along_v.chunks_exact(width).enumerate() {
            let s = (PI * (y as f32 + 0.5) / height as f32).sin();
            weights.extend((0..width).map(|x| {
                let (left, right) = (blurred[(x + width - 1) % width], blurred[(x + 1) % width]);
                (SIDE * left + MIDDLE * blurred[x] + SIDE * right) * s
            }));
        }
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

    /// Bilinear between texel centres ((i + ½)/width, (j + ½)/height), wrapping around in u and
    /// clamped at the poles, as image textures are filtered (and Mitsuba's `envmap`).
    fn lookup(&self, uv: Vec2) -> Rgb {
        let (w, h) = (self.width as i64, self.height as i64);
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let i0 = (x0 as i64).rem_euclid(w);
        let i1 = (i0 + 1) % w;
        let j0 = (y0 as i64).clamp(0, h - 1);
        let j1 = (y0 as i64 + 1).clamp(0, h - 1);
        let texel = |i: i64, j: i64| self.texels[(j * w + i) as usize];
        let top = texel(i0, j0) * (1.0 - fx) + texel(i1, j0) * fx;
        let bottom = texel(i0, j1) * (1.0 - fx) + texel(i1, j1) * fx;
        top * (1.0 - fy) + bottom * fy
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4×2 map, black but for one texel (column 1 of the top row).
    fn one_bright_texel() -> EnvironmentMap {
        let mut texels = vec![Rgb::ZERO; 8];
        texels[1] = Rgb::splat(8.0);
        EnvironmentMap::new(4, 2, texels, 0.0)
    }

    #[test]
    fn map_is_bilinear_between_texel_centres() {
        let m = one_bright_texel();
        let at = |u: f32, v: f32| m.lookup(m.to_uv(m.from_uv(Vec2::new(u, v)))).x;
        let close = |a: f32, b: f32| (a - b).abs() < 1e-3;
        assert!(close(at(1.5 / 4.0, 0.25), 8.0), "texel centre: {}", at(1.5 / 4.0, 0.25));
        assert!(close(at(2.0 / 4.0, 0.25), 4.0), "between columns: {}", at(2.0 / 4.0, 0.25));
        assert!(close(at(2.0 / 4.0, 0.5), 2.0), "between columns and rows: {}", at(2.0 / 4.0, 0.5));
        assert!(close(at(1.5 / 4.0, 0.1), 8.0), "above the top row's centres: {}", at(1.5 / 4.0, 0.1));
        assert!(close(at(3.5 / 4.0, 0.25), 0.0), "two columns away: {}", at(3.5 / 4.0, 0.25));
        // Around the seam: column 3 and column 0 are neighbours.
        let mut texels = vec![Rgb::ZERO; 8];
        texels[3] = Rgb::splat(8.0);
        let seam = EnvironmentMap::new(4, 2, texels, 0.0);
        assert!(close(seam.lookup(Vec2::new(0.0, 0.25)).x, 4.0));
        assert!(close(seam.lookup(Vec2::new(0.999, 0.25)).x, 8.0 * 0.504));
    }

    #[test]
    fn density_covers_the_bilinear_radiance() {
        // Wherever the filtered map gives light, importance sampling can find it.
        let env = Environment::Map(std::sync::Arc::new(one_bright_texel()));
        let mut rng = crate::rng::SequentialRng::new(9);
        let mut lit = 0;
        for _ in 0..20_000 {
            let w = crate::sampling::uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            if env.radiance(w).x > 0.0 && (1.0 - w.y * w.y) > 1e-6 {
                lit += 1;
                assert!(env.pdf(w) > 0.0, "radiance {} but no density at {w:?}", env.radiance(w).x);
            }
        }
        assert!(lit > 1000, "{lit}");
    }
}
