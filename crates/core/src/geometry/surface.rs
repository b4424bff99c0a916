//! Posing a surface address (instance, primitive, barycentrics) at a time.
//!
//! World positions are always derived here, never stored as the truth: the time perturbation
//! re-poses the same address at another moment.

use super::accel::{Accel, Hit};
use super::mesh::TriangleMesh;
use super::placement::Placement;
use super::ray::Ray;
use crate::math::{gamma, Affine3A, Frame, Vec2, Vec3, Vec3A, Vec4};

#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    pub p: Vec3,
    /// Absolute error bound on each coordinate of `p`, widened by the ray-triangle test's own
    /// uncertainty near the surface: what a ray leaving `p` must clear.
    pub p_error: Vec3,
    /// Geometric normal of the front face (counter-clockwise winding seen from the front, in
    /// world space; a mirroring transform flips it).
    pub ng: Vec3,
    /// Shading frame; `frame.n` is the interpolated normal, turned to the side of `ng`.
    pub frame: Frame,
    pub uv: Vec2,
    pub instance: u32,
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
    pub time: f64,
    pub material: u32,
    /// World area of the triangle at this time (for area-measure pdfs).
    pub triangle_area: f32,
}

impl Accel {
    /// World-space geometry of a surface address at time t.
    pub fn pose(&self, instance: u32, prim: u32, b1: f32, b2: f32, time: f64) -> SurfacePoint {
        self.pose_with::<true>(instance, prim, b1, b2, time)
    }

    /// `pose` without the shading normal: the frame is built on the geometric normal. For points
    /// whose shading normal nothing reads (points sampled on emitters, whose emission and
    /// densities are defined by `ng`); it saves the normal interpolation at every light sample.
    pub fn pose_geometric(&self, instance: u32, prim: u32, b1: f32, b2: f32, time: f64) -> SurfacePoint {
        self.pose_with::<false>(instance, prim, b1, b2, time)
    }

    #[inline]
    fn pose_with<const SHADING: bool>(&self, instance: u32, prim: u32, b1: f32, b2: f32, time: f64) -> SurfacePoint {
        let inst = &self.instances[instance as usize];
        let material = inst.material as u32;
        let face = self.static_faces(instance as usize).get(prim as usize).copied();
        self.with_placement(instance as usize, time, |pl| {
            pose_on_mesh::<SHADING>(&self.meshes[inst.mesh], pl, face, prim, b1, b2, time, instance, material)
        })
    }

    pub fn pose_hit(&self, hit: &Hit, time: f64) -> SurfacePoint {
        self.pose(hit.instance, hit.prim, hit.b1, hit.b2, time)
    }
}

/// A triangle's world front-face normal (xyz) and doubled area (w) under `o2w`.
#[inline]
pub(crate) fn world_face(o2w: &Affine3A, [p0, p1, p2]: [Vec3A; 3]) -> Vec4 {
    // Transformed edges already carry any mirroring, so the cross product is the world front face.
    let c = o2w.transform_vector3a(p1 - p0).cross(o2w.transform_vector3a(p2 - p0));
    let area2 = c.length();
    let ng = if area2 > 0.0 { c / area2 } else { Vec3A::Z };
    ng.extend(area2)
}

/// Posing proper, in SIMD lanes (`Vec3A`): this runs at every hit and every light sample.
#[allow(clippy::too_many_arguments)]
#[inline]
fn pose_on_mesh<const SHADING: bool>(mesh: &TriangleMesh, pl: &Placement, face: Option<Vec4>, prim: u32, b1: f32, b2: f32, time: f64, instance: u32, material: u32) -> SurfacePoint {
    let o2w = &pl.object_to_world;
    let [i0, i1, i2] = mesh.indices[prim as usize];
    let [p0, p1, p2] = mesh.vertices(prim as usize).map(Vec3A::from);
    let b0 = 1.0 - b1 - b2;
    let (w0, w1, w2) = (p0 * b0, p1 * b1, p2 * b2);
    let p_obj = w0 + w1 + w2;
    // Interpolation error, plus what the ray-triangle test itself cannot resolve: it decides the
    // side of the plane only to within its rounding, which grows with |o − p0| and so with the
    // triangle's edges (pbrt rejects such hits inside its test; here the offset clears them).
    let err_obj = (w0.abs() + w1.abs() + w2.abs()) * gamma(7) + ((p1 - p0).abs() + (p2 - p0).abs()) * gamma(8);
    let p = o2w.transform_point3a(p_obj);
    // |M|·e + (|M|·|p| + |t|)·γ3, with the two products folded into one.
    let p_error = pl.abs_linear * (err_obj + p_obj.abs() * gamma(3)) + pl.abs_translation * gamma(3);

    let face = face.unwrap_or_else(|| world_face(o2w, [p0, p1, p2]));
    let (ng, area2) = (Vec3A::from_vec4(face), face.w);
    let ns = match &mesh.normals {
        Some(n) if SHADING => {
            let v = Vec3A::from(n[i0 as usize]) * b0 + Vec3A::from(n[i1 as usize]) * b1 + Vec3A::from(n[i2 as usize]) * b2;
            let w = pl.normal_matrix * v;
            let l = w.length();
            if l > 0.0 && l.is_finite() {
                let w = w / l;
                if w.dot(ng) < 0.0 {
                    -w
                } else {
                    w
                }
            } else {
                ng
            }
        }
        _ => ng,
    };
    let uv = match &mesh.uvs {
        Some(t) => t[i0 as usize] * b0 + t[i1 as usize] * b1 + t[i2 as usize] * b2,
        None => Vec2::new(b1, b2),
    };
    let ns = Vec3::from(ns);
    let frame = match &mesh.tangents {
        Some(t) if SHADING => {
            let tv = t[i0 as usize] * b0 + t[i1 as usize] * b1 + t[i2 as usize] * b2;
            Frame::from_normal_tangent(ns, o2w.transform_vector3(tv.truncate()))
        }
        _ => Frame::from_normal(ns),
    };
    SurfacePoint {
        p: p.into(),
        p_error: p_error.into(),
        ng: ng.into(),
        frame,
        uv,
        instance,
        prim,
        b1,
        b2,
        time,
        material,
        triangle_area: 0.5 * area2,
    }
}

impl SurfacePoint {
    /// Ray origin pushed off the surface along the geometric normal, to the side `w` leaves
    /// from, by the error box's extent along the normal (pbrt-v4's offset). Symmetric: the same
    /// rule is used at both ends of a segment.
    ///
    /// pbrt then steps each coordinate one float further out, because rounding p + offset may
    /// fall short; instead the distance is enlarged by what that rounding can lose along the
    /// unit normal, at most (ε/2)·(|n|·|p|) plus ε of the distance itself (γ's cover it with
    /// room for the rounding of the bound), which costs a few multiplies instead of bit steps.
    #[inline]
    pub fn offset_origin(&self, w: Vec3) -> Vec3 {
        let n = self.ng;
        let abs_n = n.abs();
        let d = abs_n.dot(self.p_error) * (1.0 + gamma(4)) + abs_n.dot(self.p.abs()) * gamma(2);
        if w.dot(n) < 0.0 {
            self.p - n * d
        } else {
            self.p + n * d
        }
    }

    #[inline]
    pub fn spawn_ray(&self, w: Vec3) -> Ray {
        Ray::new(self.offset_origin(w), w, self.time)
    }

    /// A shadow ray segment from this point to `target` (itself offset if it is a surface).
    #[inline]
    pub fn spawn_ray_to(&self, target: Vec3) -> Ray {
        let o = self.offset_origin(target - self.p);
        // Stop just short of the far end so the target surface itself is not counted as a blocker.
        Ray::segment(o, target - o, 1.0 - 1e-4, self.time)
    }

    #[inline]
    pub fn spawn_ray_to_surface(&self, other: &SurfacePoint) -> Ray {
        let o = self.offset_origin(other.p - self.p);
        let t = other.offset_origin(o - other.p);
        Ray::segment(o, t - o, 1.0 - 1e-4, self.time)
    }
}
