//! The camera, animated like any node: a pinhole perspective camera, or an orthographic one.
//! Its field of view (or orthographic height) may be animated too (a zoom: KHR_animation_pointer
//! on yfov or ymag), so everything that depends on the film plane's size takes a time.
//!
//! Film coordinates are continuous pixel positions: (0, 0) is the top-left corner of the image,
//! (W, H) the bottom-right; pixel (i, j) covers [i, i+1) × [j, j+1). Importance is normalised so
//! that a pixel of area 1 integrates to 1 (notes §1.3): a pixel's value is the mean radiance
//! arriving through it, which is what the box pixel filter of the path tracer estimates too.

use crate::animation::{Motion, Track};
use crate::geometry::Ray;
use crate::math::{Vec2, Vec3};

/// How the camera turns film positions into rays. Either way the vertical extent is the
/// file's and the horizontal one follows the film's aspect (as Mitsuba with `fov_axis = y`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lens {
    /// Rays from the node's origin through a film plane at distance 1; `yfov` in radians.
    Perspective { yfov: f32 },
    /// Parallel rays down the node's −Z from a film plane through its origin, `ymag` world
    /// units from the centre to the top edge (glTF's orthographic camera).
    Orthographic { ymag: f32 },
}

/// The lens at `time` when `keys` animate its yfov or ymag. A key outside the lens's range (a
/// spline overshooting) is clamped into it: yfov to (0, π), ymag to positive values.
pub fn lens_at(lens: Lens, keys: Option<&Track<f32>>, time: f64) -> Lens {
    let Some(keys) = keys else { return lens };
    let v = keys.sample(time as f32);
    match lens {
        Lens::Perspective { .. } => Lens::Perspective { yfov: v.clamp(1e-4, std::f32::consts::PI - 1e-4) },
        Lens::Orthographic { .. } => Lens::Orthographic { ymag: v.max(1e-6) },
    }
}

/// The lens's animatable parameter: yfov or ymag.
pub fn lens_parameter(lens: Lens) -> f32 {
    match lens {
        Lens::Perspective { yfov } => yfov,
        Lens::Orthographic { ymag } => ymag,
    }
}

#[derive(Clone, Debug)]
pub struct Camera {
    pub motion: Motion,
    pub lens: Lens,
    /// The lens's yfov (perspective, radians) or ymag (orthographic) over time, if animated;
    /// `lens` holds the file's static value.
    pub lens_keys: Option<Track<f32>>,
    pub width: u32,
    pub height: u32,
    /// Half the film plane's height and width for the static lens: on the plane at distance 1
    /// (perspective, the tangents of the half angles), or in world units (orthographic).
    half_y: f32,
    half_x: f32,
}

/// A point's projection onto the film and the camera importance there.
#[derive(Clone, Copy, Debug)]
pub struct Projection {
    pub film: Vec2,
    /// W_e for the pixel-area-1 normalisation. For an orthographic camera, whose importance is
    /// a delta in direction, the factor in front of the delta: per unit area of the film plane,
    /// like a directional light's irradiance.
    pub importance: f32,
    /// Unit direction from the camera's point `origin` to the point, and the distance
    /// (infinite for a direction, `project_direction`).
    pub dir: Vec3,
    pub dist: f32,
    pub origin: Vec3,
    /// Cosine between `dir` and the optical axis (1 for an orthographic camera).
    pub cos_theta: f32,
}

impl Camera {
    pub fn new(motion: Motion, lens: Lens, width: u32, height: u32) -> Self {
        let (half_x, half_y) = Self::half_extents(lens, lens_parameter(lens), width, height);
        Camera { motion, lens, lens_keys: None, width, height, half_y, half_x }
    }

    /// The camera with its yfov or ymag animated by `keys` (None: the static lens).
    pub fn with_lens_keys(self, keys: Option<Track<f32>>) -> Self {
        Camera { lens_keys: keys, ..self }
    }

    /// Whether it moves or zooms at all.
    pub fn is_animated(&self) -> bool {
        self.motion.is_animated() || self.lens_keys.is_some()
    }

    /// Whether it is the same at every time in [a, b] (seconds).
    pub fn constant_over(&self, a: f64, b: f64) -> bool {
        self.motion.constant_over(a, b) && self.lens_keys.as_ref().is_none_or(|k| k.constant_over(a as f32, b as f32))
    }

    /// The camera as it is at `time`, no longer animated.
    pub fn frozen_at(&self, time: f64) -> Self {
        Camera::new(Motion::fixed(self.motion.at(time)), lens_at(self.lens, self.lens_keys.as_ref(), time), self.width, self.height)
    }

    pub fn with_resolution(&self, width: u32, height: u32) -> Self {
        Camera::new(self.motion.clone(), self.lens, width, height).with_lens_keys(self.lens_keys.clone())
    }

    /// Half the film plane's width and height for a lens of yfov or ymag `parameter`.
    fn half_extents(lens: Lens, parameter: f32, width: u32, height: u32) -> (f32, f32) {
        let half_y = match lens {
            Lens::Perspective { .. } => (0.5 * parameter).tan(),
            Lens::Orthographic { .. } => parameter,
        };
        (half_y * width as f32 / height as f32, half_y)
    }

    /// Half the film plane's width and height at `time`.
    #[inline]
    fn half_extents_at(&self, time: f64) -> (f32, f32) {
        match &self.lens_keys {
            None => (self.half_x, self.half_y),
            Some(keys) => self.zoomed_half_extents(keys, time),
        }
    }

    /// `half_extents_at` for an animated lens: out of line, so that the static lens's path,
    /// inlined into every camera ray, stays small.
    #[inline(never)]
    fn zoomed_half_extents(&self, keys: &Track<f32>, time: f64) -> (f32, f32) {
        Self::half_extents(self.lens, lens_parameter(lens_at(self.lens, Some(keys), time)), self.width, self.height)
    }

    /// Whether every ray leaves in the same direction (from points on a film plane).
    pub fn is_orthographic(&self) -> bool {
        matches!(self.lens, Lens::Orthographic { .. })
    }

    /// The film position's point on the film plane, in camera space (z = −1 for a perspective
    /// camera, the direction through it; z = 0 for an orthographic one).
    fn film_point(&self, film: Vec2, time: f64) -> Vec3 {
        let (half_x, half_y) = self.half_extents_at(time);
        let x = (2.0 * film.x / self.width as f32 - 1.0) * half_x;
        let y = (1.0 - 2.0 * film.y / self.height as f32) * half_y;
        match self.lens {
            Lens::Perspective { .. } => Vec3::new(x, y, -1.0),
            Lens::Orthographic { .. } => Vec3::new(x, y, 0.0),
        }
    }

    /// The primary ray through a film position at time t (unit direction).
    #[inline]
    pub fn generate_ray(&self, film: Vec2, time: f64) -> Ray {
        let m = self.motion.at(time);
        let q = self.film_point(film, time);
        match self.lens {
            Lens::Perspective { .. } => Ray::new(m.transform_point3(Vec3::ZERO), m.transform_vector3(q).normalize(), time),
            Lens::Orthographic { .. } => Ray::new(m.transform_point3(q), m.transform_vector3(-Vec3::Z).normalize(), time),
        }
    }

    /// Area of one pixel on the film plane at `time` (at distance 1 in front of the pinhole, or
    /// in world units for an orthographic camera).
    pub fn pixel_area(&self, time: f64) -> f32 {
        let (half_x, half_y) = self.half_extents_at(time);
        4.0 * half_x * half_y / (self.width * self.height) as f32
    }

    /// W_e at `time` for a direction making angle θ with the optical axis (perspective). An
    /// orthographic camera sees along the axis only, with 1 / pixel area in front of that delta.
    pub fn importance(&self, cos_theta: f32, time: f64) -> f32 {
        if cos_theta <= 0.0 {
            return 0.0;
        }
        let pixel_area = self.pixel_area(time);
        if self.is_orthographic() {
            return 1.0 / pixel_area;
        }
        let c2 = cos_theta * cos_theta;
        1.0 / (pixel_area * c2 * c2)
    }

    /// Projects a world point at time t onto the film, or None if it is behind or off the film.
    /// Through an orthographic camera a point is seen from the foot of its perpendicular on the
    /// film plane.
    pub fn project(&self, p: Vec3, time: f64) -> Option<Projection> {
        let m = self.motion.at(time);
        let centre = m.transform_point3(Vec3::ZERO);
        let local = m.inverse().transform_vector3(p - centre);
        // Rigid camera transforms keep lengths; a scaled camera node would distort W_e, so use
        // the world distance for the measure and the local direction for the film position.
        if local.z >= 0.0 {
            return None;
        }
        let q = match self.lens {
            Lens::Perspective { .. } => local / -local.z,
            Lens::Orthographic { .. } => local,
        };
        let (half_x, half_y) = self.half_extents_at(time);
        let film = Vec2::new((q.x / half_x + 1.0) * 0.5 * self.width as f32, (1.0 - q.y / half_y) * 0.5 * self.height as f32);
        if film.x < 0.0 || film.y < 0.0 || film.x >= self.width as f32 || film.y >= self.height as f32 {
            return None;
        }
        let origin = match self.lens {
            Lens::Perspective { .. } => centre,
            Lens::Orthographic { .. } => m.transform_point3(Vec3::new(local.x, local.y, 0.0)),
        };
        let dv = p - origin;
        let dist = dv.length();
        let dir = dv / dist;
        let cos_theta = -local.z / local.length();
        Some(Projection { film, importance: self.importance(cos_theta, time), dir, dist, origin, cos_theta: if self.is_orthographic() { 1.0 } else { cos_theta } })
    }

    /// Projects a direction from the pinhole at time t (a point at infinity, such as the
    /// environment seen through the film). None off the film, and for an orthographic camera,
    /// whose film position of a direction depends on where on the film plane the ray starts.
    pub fn project_direction(&self, dir: Vec3, time: f64) -> Option<Projection> {
        if self.is_orthographic() {
            return None;
        }
        let m = self.motion.at(time);
        let centre = m.transform_point3(Vec3::ZERO);
        let far = self.project(centre + dir.normalize() * 1e3, time)?;
        Some(Projection { dist: f32::INFINITY, dir: dir.normalize(), ..far })
    }

    /// The density, per unit area at a point with geometric normal `ng` seen through `proj`, of
    /// the point a film position drawn uniformly in its pixel reaches: the camera edge's factor
    /// W·G in the path contribution (notes §1.3), which sampling the film cancels exactly.
    pub fn area_density(&self, proj: &Projection, ng: Vec3) -> f32 {
        let cos_point = ng.dot(proj.dir).abs();
        match self.lens {
            Lens::Perspective { .. } => proj.importance * proj.cos_theta * cos_point / (proj.dist * proj.dist),
            // Rays are parallel: film-plane area maps to area at the point by |cos| alone.
            Lens::Orthographic { .. } => proj.importance * cos_point,
        }
    }

    /// `area_density` for a direction (`project_direction`): per unit solid angle at the pinhole.
    pub fn solid_angle_density(&self, proj: &Projection) -> f32 {
        proj.importance * proj.cos_theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Affine3A;

    #[test]
    fn project_inverts_generate_ray() {
        let cam = Camera::new(Motion::fixed(Affine3A::from_translation(Vec3::new(1.0, 2.0, 3.0))), Lens::Perspective { yfov: 0.7 }, 64, 48);
        for film in [Vec2::new(0.5, 0.5), Vec2::new(31.2, 17.9), Vec2::new(63.7, 47.1)] {
            let r = cam.generate_ray(film, 0.0);
            let pr = cam.project(r.at(5.0), 0.0).unwrap();
            assert!((pr.film - film).length() < 1e-3, "{:?} vs {:?}", pr.film, film);
        }
    }

    #[test]
    fn importance_integrates_to_one_per_pixel() {
        // ∫ W_e cos θ dω over one pixel = 1: sum over a pixel with solid angle dω = cos³θ dA.
        let cam = Camera::new(Motion::fixed(Affine3A::IDENTITY), Lens::Perspective { yfov: 0.9 }, 16, 16);
        let n = 200;
        let mut acc = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let film = Vec2::new(3.0 + (i as f32 + 0.5) / n as f32, 5.0 + (j as f32 + 0.5) / n as f32);
                let d = cam.film_point(film, 0.0);
                let cos = 1.0 / d.length();
                let domega = cam.pixel_area(0.0) / (n * n) as f32 * cos * cos * cos;
                acc += (cam.importance(cos, 0.0) * cos * domega) as f64;
            }
        }
        assert!((acc - 1.0).abs() < 1e-4, "{acc}");
    }
}
