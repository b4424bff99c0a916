//! Where light paths start (light tracing): a point on a light and the direction its light
//! leaves in, with the throughput the path starts with.
//!
//! Area lights emit from points chosen by area, cosine-weighted about the front (either face
//! of a two-sided one); point lights in every direction, spot lights uniformly inside their
//! outer cone. Distant light (the environment, directional lights) enters through a disk
//! across the scene's bounds, perpendicular to its direction, as pbrt's infinite lights do.

use super::punctual::spot_falloff;
use super::{Light, LightSampler};
use crate::geometry::{Accel, GeometricPoint};
use crate::material::Texture;
use crate::math::{Frame, Rgb, Vec2, Vec3};
use crate::sampling::{concentric_disk, cosine_hemisphere, uniform_cone, uniform_cone_pdf, uniform_sphere, UNIFORM_SPHERE_PDF};
use super::environment::Environment;
use std::f32::consts::PI;

/// The start of a light path.
#[derive(Clone, Copy, Debug)]
pub struct Emission {
    pub p: Vec3,
    /// The area light's surface point (None for point, spot and distant lights).
    pub surface: Option<GeometricPoint>,
    /// Unit direction the light travels in.
    pub dir: Vec3,
    /// Le·|cos θ| / (pdf of the point · pdf of the direction), light selection included.
    pub weight: Rgb,
    /// For an area light: the radiance its front emits at `p` and whether the back emits too,
    /// and the area density of the point (selection included), so that the point itself can be
    /// connected to the camera.
    pub radiance: Rgb,
    pub two_sided: bool,
    pub pdf_area: f32,
}

impl LightSampler {
    /// Samples the start of a light path at time `time`: `u_select` picks a light by power,
    /// `u_point` the point and `u_dir` the direction.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_emission(
        &self,
        accel: &Accel,
        textures: &[Texture],
        env: Option<&Environment>,
        time: f64,
        u_select: f32,
        u_point: Vec2,
        u_dir: Vec2,
    ) -> Option<Emission> {
        let (i, pmf) = self.selection.choose(time, u_select)?;
        let none = Emission { p: Vec3::ZERO, surface: None, dir: Vec3::Z, weight: Rgb::ZERO, radiance: Rgb::ZERO, two_sided: false, pdf_area: 0.0 };
        match &self.lights[i] {
            Light::Area(a) => {
                let point = a.choose(accel, textures, time, u_point)?;
                let pdf_area = pmf * point.pdf_area;
                // A two-sided light picks its face with the first half of u_dir.x.
                let (side, ux) = match (point.two_sided, u_dir.x < 0.5) {
                    (false, _) => (1.0, u_dir.x),
                    (true, true) => (1.0, 2.0 * u_dir.x),
                    (true, false) => (-1.0, 2.0 * u_dir.x - 1.0),
                };
                let n = point.sp.ng * side;
                let dir = Frame::from_normal(n).to_world(cosine_hemisphere(Vec2::new(ux, u_dir.y)));
                let faces = if point.two_sided { 2.0 } else { 1.0 };
                // Le·cos / (pdf_area · cos/π · 1/faces).
                let weight = point.radiance * (PI * faces / pdf_area);
                Some(Emission { p: point.sp.p, surface: Some(point.sp), dir, weight, radiance: point.radiance, two_sided: point.two_sided, pdf_area })
            }
            Light::Punctual(l) => {
                let m = l.motion.at(time);
                let p = m.transform_point3(Vec3::ZERO);
                let axis = m.transform_vector3(-Vec3::Z).normalize();
                let cone = l.cone_at(time);
                let (dir, pdf_dir) = match cone {
                    None => (uniform_sphere(u_dir), UNIFORM_SPHERE_PDF),
                    Some((cos_outer, _)) => (Frame::from_normal(axis).to_world(uniform_cone(u_dir, cos_outer)), uniform_cone_pdf(cos_outer)),
                };
                let weight = l.intensity_at(time) * (spot_falloff(cone, dir.dot(axis)) / (pmf * pdf_dir));
                Some(Emission { p, dir, weight, ..none })
            }
            Light::Directional(l) => {
                let dir = l.direction(time);
                if dir == Vec3::ZERO {
                    return None;
                }
                let (p, pdf_disk) = entry_point(accel, dir, u_point);
                Some(Emission { p, dir, weight: l.irradiance_at(time) / (pmf * pdf_disk), ..none })
            }
            Light::Environment => {
                let s = env?.sample(Vec3::ZERO, u_dir)?;
                let dir = -s.wi;
                let (p, pdf_disk) = entry_point(accel, dir, u_point);
                Some(Emission { p, dir, weight: s.radiance / (pmf * s.pdf * pdf_disk), ..none })
            }
        }
    }
}

/// A point where distant light travelling along `dir` enters the scene: uniform on the disk of
/// the bounds' radius, perpendicular to `dir`, just outside the bounds; and its area density.
fn entry_point(accel: &Accel, dir: Vec3, u: Vec2) -> (Vec3, f32) {
    let b = accel.world_bounds();
    let (centre, radius) = if b.is_empty() { (Vec3::ZERO, 1.0) } else { (b.center(), (0.5 * b.extent().length()).max(1e-3)) };
    let frame = Frame::from_normal(dir);
    let d = concentric_disk(u) * radius;
    let p = centre - dir * radius + frame.s * d.x + frame.t * d.y;
    (p, 1.0 / (PI * radius * radius))
}
