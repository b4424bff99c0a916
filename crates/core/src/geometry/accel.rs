//! Two-level acceleration: object-space BVHs per mesh and a top level over instances whose
//! transforms are functions of time. Instance boxes cover the whole swept motion, so one top
//! level answers queries at any time.

use super::bvh::Bvh;
use super::mesh::TriangleMesh;
use super::ray::Ray;
use crate::animation::Motion;
use crate::math::{Aabb, Affine3A};

/// A placement of a mesh in the world with its own motion and material.
#[derive(Clone, Debug)]
pub struct Instance {
    pub name: String,
    pub mesh: usize,
    pub material: usize,
    pub motion: Motion,
}

/// The surface address of a hit: enough to re-pose the same point at another time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub instance: u32,
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
    /// Ray parameter of the hit (in units of the ray's direction).
    pub t: f32,
}

#[derive(Clone, Debug)]
pub struct Accel {
    pub meshes: Vec<TriangleMesh>,
    pub instances: Vec<Instance>,
    top: Bvh,
    /// (object→world, world→object) for instances that do not move.
    fixed: Vec<Option<(Affine3A, Affine3A)>>,
    /// Identifies this structure in the per-thread transform cache.
    id: u64,
}

type TransformPair = (Affine3A, Affine3A);

thread_local! {
    /// Transforms of animated instances at the last time queried on this thread. Paths keep
    /// one time for all their rays, so consecutive queries almost always hit.
    static TRANSFORM_CACHE: std::cell::RefCell<(u64, u64, Vec<(usize, TransformPair)>)> =
        const { std::cell::RefCell::new((u64::MAX, 0, Vec::new())) };
}

static NEXT_ACCEL_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

impl Accel {
    pub fn new(meshes: Vec<TriangleMesh>, instances: Vec<Instance>) -> Accel {
        let boxes: Vec<Aabb> = instances.iter().map(|i| i.motion.swept_bounds(&meshes[i.mesh].bounds())).collect();
        let fixed = instances
            .iter()
            .map(|i| {
                if i.motion.is_animated() {
                    None
                } else {
                    let m = i.motion.at(0.0);
                    Some((m, m.inverse()))
                }
            })
            .collect();
        let id = NEXT_ACCEL_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Accel { top: Bvh::build(&boxes), meshes, instances, fixed, id }
    }

    /// Object→world and world→object transforms of an instance at time t.
    #[inline]
    pub fn transforms(&self, instance: usize, time: f64) -> (Affine3A, Affine3A) {
        match self.fixed[instance] {
            Some(p) => p,
            None => TRANSFORM_CACHE.with(|c| {
                let mut c = c.borrow_mut();
                if c.0 != self.id || c.1 != time.to_bits() {
                    c.0 = self.id;
                    c.1 = time.to_bits();
                    c.2.clear();
                }
                // Only the animated instances this path has met: a short list.
                if let Some((_, p)) = c.2.iter().find(|(i, _)| *i == instance) {
                    return *p;
                }
                let m = self.instances[instance].motion.at(time);
                let p = (m, m.inverse());
                c.2.push((instance, p));
                p
            }),
        }
    }

    pub fn world_bounds(&self) -> Aabb {
        self.top.bounds()
    }

    /// Closest hit along the ray at the ray's time.
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        self.top.traverse(ray.o, ray.d, ray.t_max, |inst, t_max| {
            let (_, w2o) = self.transforms(inst as usize, ray.time);
            let (o, d, dt) = to_object_space(&w2o, ray);
            let mesh = &self.meshes[self.instances[inst as usize].mesh];
            match mesh.intersect(o, d, t_max - dt) {
                Some((prim, h)) => {
                    let t = h.t + dt;
                    best = Some(Hit { instance: inst, prim, b1: h.b1, b2: h.b2, t });
                    t
                }
                None => t_max,
            }
        });
        best
    }

    /// Whether anything blocks the open segment (0, t_max) of the ray.
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.top.traverse(ray.o, ray.d, ray.t_max, |inst, t_max| {
            let (_, w2o) = self.transforms(inst as usize, ray.time);
            let (o, d, dt) = to_object_space(&w2o, ray);
            let mesh = &self.meshes[self.instances[inst as usize].mesh];
            if mesh.occluded(o, d, t_max - dt) {
                -1.0
            } else {
                t_max
            }
        }) < 0.0
    }
}

/// The ray in an instance's object space. The direction is not renormalised, so the ray
/// parameter means the same point in both spaces. The transformed origin carries rounding error;
/// like pbrt, it is moved forward to the edge of its error box (by `dt` in ray parameter) so a
/// ray leaving an offset surface point cannot fall back onto that surface.
#[inline]
fn to_object_space(w2o: &Affine3A, ray: &Ray) -> (glam::Vec3, glam::Vec3, f32) {
    let o = w2o.transform_point3(ray.o);
    let d = w2o.transform_vector3(ray.d);
    let m = glam::Mat3::from(w2o.matrix3);
    let abs_m = glam::Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
    let err = (abs_m * ray.o.abs() + glam::Vec3::from(w2o.translation).abs()) * crate::math::gamma(3);
    let l2 = d.length_squared();
    if l2 > 0.0 {
        let dt = d.abs().dot(err) / l2;
        (o + d * dt, d, dt)
    } else {
        (o, d, 0.0)
    }
}
