//! Posing a surface address (instance, primitive, barycentrics) at a time.
//!
//! World positions are always derived here, never stored as the truth: the time perturbation
//! re-poses the same address at another moment.

use super::accel::{Accel, Hit};
use super::ray::Ray;
use crate::math::{gamma, next_float_down, next_float_up, Frame, Vec2, Vec3};

#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    pub p: Vec3,
    /// Absolute error bound on each coordinate of `p`.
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
        let inst = &self.instances[instance as usize];
        let mesh = &self.meshes[inst.mesh];
        let (o2w, w2o) = self.transforms(instance as usize, time);
        let [i0, i1, i2] = mesh.indices[prim as usize];
        let [p0, p1, p2] = mesh.vertices(prim as usize);
        let b0 = 1.0 - b1 - b2;
        let p_obj = p0 * b0 + p1 * b1 + p2 * b2;
        let err_obj = (p0 * b0).abs() + (p1 * b1).abs() + (p2 * b2).abs();
        let err_obj = err_obj * gamma(7);
        let m3 = glam::Mat3::from(o2w.matrix3);
        let abs_m = glam::Mat3::from_cols(m3.x_axis.abs(), m3.y_axis.abs(), m3.z_axis.abs());
        let p = o2w.transform_point3(p_obj);
        let p_error = abs_m * err_obj + (abs_m * p_obj.abs() + Vec3::from(o2w.translation).abs()) * gamma(3);

        let e1 = o2w.transform_vector3(p1 - p0);
        let e2 = o2w.transform_vector3(p2 - p0);
        let c = e1.cross(e2);
        let area2 = c.length();
        // Transformed edges already carry any mirroring, so the cross product is the world front face.
        let ng = if area2 > 0.0 { c / area2 } else { Vec3::Z };
        let normal_matrix = glam::Mat3::from(w2o.matrix3).transpose();
        let ns = match &mesh.normals {
            Some(n) => {
                let v = n[i0 as usize] * b0 + n[i1 as usize] * b1 + n[i2 as usize] * b2;
                let w = normal_matrix * v;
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
            None => ng,
        };
        let uv = match &mesh.uvs {
            Some(t) => t[i0 as usize] * b0 + t[i1 as usize] * b1 + t[i2 as usize] * b2,
            None => Vec2::new(b1, b2),
        };
        let frame = match &mesh.tangents {
            Some(t) => {
                let tv = t[i0 as usize] * b0 + t[i1 as usize] * b1 + t[i2 as usize] * b2;
                Frame::from_normal_tangent(ns, o2w.transform_vector3(tv.truncate()))
            }
            None => Frame::from_normal(ns),
        };
        SurfacePoint {
            p,
            p_error,
            ng,
            frame,
            uv,
            instance,
            prim,
            b1,
            b2,
            time,
            material: inst.material as u32,
            triangle_area: 0.5 * area2,
        }
    }

    pub fn pose_hit(&self, hit: &Hit, time: f64) -> SurfacePoint {
        self.pose(hit.instance, hit.prim, hit.b1, hit.b2, time)
    }
}

impl SurfacePoint {
    /// Ray origin pushed off the surface along the geometric normal by the error bound, to the
    /// side `w` leaves from (pbrt-v4's scheme). Symmetric: the same rule is used at both ends.
    pub fn offset_origin(&self, w: Vec3) -> Vec3 {
        let n = self.ng;
        let d = n.abs().dot(self.p_error);
        let mut offset = n * d;
        if w.dot(n) < 0.0 {
            offset = -offset;
        }
        let mut po = self.p + offset;
        for i in 0..3 {
            if offset[i] > 0.0 {
                po[i] = next_float_up(po[i]);
            } else if offset[i] < 0.0 {
                po[i] = next_float_down(po[i]);
            }
        }
        po
    }

    pub fn spawn_ray(&self, w: Vec3) -> Ray {
        Ray::new(self.offset_origin(w), w, self.time)
    }

    /// A shadow ray segment from this point to `target` (itself offset if it is a surface).
    pub fn spawn_ray_to(&self, target: Vec3) -> Ray {
        let o = self.offset_origin(target - self.p);
        // Stop just short of the far end so the target surface itself is not counted as a blocker.
        Ray::segment(o, target - o, 1.0 - 1e-4, self.time)
    }

    pub fn spawn_ray_to_surface(&self, other: &SurfacePoint) -> Ray {
        let o = self.offset_origin(other.p - self.p);
        let t = other.offset_origin(o - other.p);
        Ray::segment(o, t - o, 1.0 - 1e-4, self.time)
    }
}
