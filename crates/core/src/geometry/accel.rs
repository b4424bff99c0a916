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
}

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
        Accel { top: Bvh::build(&boxes), meshes, instances, fixed }
    }

    /// Object→world and world→object transforms of an instance at time t.
    #[inline]
    pub fn transforms(&self, instance: usize, time: f64) -> (Affine3A, Affine3A) {
        match self.fixed[instance] {
            Some(p) => p,
            None => {
                let m = self.instances[instance].motion.at(time);
                (m, m.inverse())
            }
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
            let o = w2o.transform_point3(ray.o);
            // Not renormalised: the ray parameter must mean the same distance in both spaces.
            let d = w2o.transform_vector3(ray.d);
            let mesh = &self.meshes[self.instances[inst as usize].mesh];
            match mesh.intersect(o, d, t_max) {
                Some((prim, h)) => {
                    best = Some(Hit { instance: inst, prim, b1: h.b1, b2: h.b2, t: h.t });
                    h.t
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
            let mesh = &self.meshes[self.instances[inst as usize].mesh];
            if mesh.occluded(w2o.transform_point3(ray.o), w2o.transform_vector3(ray.d), t_max) {
                -1.0
            } else {
                t_max
            }
        }) < 0.0
    }
}
