//! Two-level acceleration: object-space BVHs per mesh and a top level over instances whose
//! transforms are functions of time. Instance boxes cover the whole swept motion, so one top
//! level answers queries at any time; a structure frozen over a shutter (`frozen_over`) sweeps
//! them over the shutter alone and answers queries at times in it.
//!
//! Instances that never move are also flattened into one world-space BVH (when that does not
//! copy too much geometry): rays then skip the per-instance transforms and the overlapping
//! instance boxes. Hits still report (instance, primitive, barycentrics), so the address stays
//! the truth: flattened instances pose on the same world triangles (`WorldMesh`), the others
//! through the object-space mesh and the instance transform at the address's time. A deforming
//! instance (`deform::Deformation`) counts as moving: its queries and poses go through its
//! deformation at the ray's or the address's time. An instance that is hidden for a while
//! (`Instance::visibility`) is not flattened either: rays pass through it while it is hidden.

use std::sync::Arc;

use super::bvh::Bvh;
use super::deform::Deformation;
use super::mesh::TriangleMesh;
use super::placement::{self, Placement};
use super::tri4::PackedBvh;
use super::ray::Ray;
use crate::animation::{Motion, Visibility};
use super::world_mesh::{WorldMesh, WorldTriangle};
use crate::math::{Aabb, Affine3A};

/// Static instances of meshes used more than once are copied into the flat world-space BVH only
/// while the copies stay under this many triangles; beyond that they are instanced.
const FLATTEN_SHARED_BUDGET: usize = 4_000_000;

/// Up to this many instances that are not flattened, rays go straight into each one's mesh BVH
/// (whose root box bounds it as well as the swept box would) instead of walking the top level:
/// the walk's set-up costs more than the mesh's own root test, measured on the demo scene.
const DIRECT_INSTANCES: usize = 2;

/// A placement of a mesh in the world with its own motion and material.
#[derive(Clone, Debug)]
pub struct Instance {
    pub name: String,
    pub mesh: usize,
    pub material: usize,
    pub motion: Motion,
    /// How the mesh's vertices move in the instance's object space, if they do (skins, animated
    /// morph weights); the mesh then holds the rest attributes and topology.
    pub deformation: Option<Arc<Deformation>>,
    /// When it is there, if not always (KHR_node_visibility animated on its node or above).
    pub visibility: Option<Visibility>,
}

impl Instance {
    /// A rigid placement.
    pub fn new(name: impl Into<String>, mesh: usize, material: usize, motion: Motion) -> Instance {
        Instance { name: name.into(), mesh, material, motion, deformation: None, visibility: None }
    }

    /// Whether it is there at `time`.
    #[inline]
    pub fn shown_at(&self, time: f64) -> bool {
        self.visibility.as_ref().is_none_or(|v| v.at(time))
    }

    /// Whether it moves, but not during [a, b] (seconds).
    pub fn motion_rests(&self, a: f64, b: f64) -> bool {
        self.motion.is_animated() && self.motion.constant_over(a, b)
    }

    /// Whether it comes and goes, but not during [a, b] (seconds).
    pub fn visibility_rests(&self, a: f64, b: f64) -> bool {
        self.visibility.as_ref().is_some_and(|v| v.fixed().is_none() && v.constant_over(a, b))
    }
}

/// World-space triangles in one BVH, with each one's (instance, primitive) address.
#[derive(Clone, Debug, Default)]
struct FlatTriangles {
    bvh: PackedBvh,
    address: Vec<(u32, u32)>,
    bounds: Aabb,
}

impl FlatTriangles {
    fn new(triangles: &[[glam::Vec3; 3]], address: Vec<(u32, u32)>) -> FlatTriangles {
        let bounds = triangles.iter().flatten().fold(Aabb::EMPTY, |mut b, &v| {
            b.grow(v);
            b
        });
        FlatTriangles { bvh: PackedBvh::build(triangles.len(), |i| triangles[i as usize]), address, bounds }
    }

    fn len(&self) -> usize {
        self.address.len()
    }

    /// The closest hit with t in (0, t_max).
    #[inline(always)]
    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        self.bvh.intersect(ray.o, ray.d, t_max).map(|(flat, h)| {
            let (instance, prim) = self.address[flat as usize];
            Hit { instance, prim, b1: h.b1, b2: h.b2, t: h.t }
        })
    }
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
    /// Shared with the structures of the same scene frozen over a shutter.
    pub meshes: Arc<Vec<TriangleMesh>>,
    pub instances: Vec<Instance>,
    /// Top level over the instances not flattened (`top_instances[i]` for leaf i).
    top: Bvh,
    top_instances: Vec<u32>,
    /// World-space triangles of flattened static instances; shared with the structures of the
    /// same scene frozen over a shutter when it is too big to flatten again for each.
    flat: Arc<FlatTriangles>,
    /// The instances fixed for a shutter (they rest during it), when they are not flattened
    /// with the static ones.
    resting: Option<FlatTriangles>,
    bounds: Aabb,
    /// Placements of the instances that do not move.
    fixed: Vec<Option<Placement>>,
    /// For flattened instances, their posing data in world space; empty for the others.
    world: Vec<WorldMesh>,
    /// Identifies this structure in the per-thread placement cache.
    id: u64,
}

static NEXT_ACCEL_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

impl Accel {
    pub fn new(mut meshes: Vec<TriangleMesh>, instances: Vec<Instance>) -> Accel {
        meshes.iter_mut().for_each(TriangleMesh::drop_flat_normals);
        Accel::over(Arc::new(meshes), instances, None, None)
    }

    /// The structure for the times [a, b] (a shutter; a = b for an instant): every instance
    /// that moves or comes and goes, but not during [a, b], is fixed as it is then, placed
    /// where it is at a and, if hidden then, hidden for good (shown ones are no longer
    /// hidden), so the rigid ones are flattened into world space; the instances that move or
    /// deform during [a, b] get boxes swept over [a, b] alone. Deforming meshes stay as they
    /// are.
    /// The meshes are shared, not copied. The instances fixed then are flattened with the
    /// static ones into one BVH (a ray then walks one tree) when that is at most
    /// `most_triangles`; otherwise into a BVH of their own, and the static one is shared.
    /// `None` when nothing would change, or when what is fixed is more than `most_triangles`.
    pub fn frozen_over(&self, a: f64, b: f64, most_triangles: usize) -> Option<Accel> {
        let tightened = self.top_instances.len() > DIRECT_INSTANCES
            && self.top_instances.iter().map(|&i| &self.instances[i as usize]).any(|i| i.motion.is_animated() || i.deformation.is_some());
        if !tightened && !self.instances.iter().any(|i| i.motion_rests(a, b) || i.visibility_rests(a, b)) {
            return None;
        }
        // The rigid instances that move, but not during [a, b]: what is flattened anew.
        let fixed_anew: usize =
            self.instances.iter().filter(|i| i.motion_rests(a, b) && i.deformation.is_none()).map(|i| self.meshes[i.mesh].triangle_count()).sum();
        if fixed_anew > most_triangles {
            return None;
        }
        let instances: Vec<Instance> = self
            .instances
            .iter()
            .map(|i| Instance {
                motion: if i.motion_rests(a, b) { Motion::fixed(i.motion.at(a)) } else { i.motion.clone() },
                visibility: match &i.visibility {
                    Some(_) if i.visibility_rests(a, b) => (!i.shown_at(a)).then(|| Visibility::constant(false)),
                    other => other.clone(),
                },
                ..i.clone()
            })
            .collect();
        let keep_static = self.flat.len() + fixed_anew > most_triangles;
        Some(Accel::over(self.meshes.clone(), instances, keep_static.then_some(self), Some((a, b))))
    }

    /// Whether the two structures share their static world-space BVH (see `frozen_over`).
    pub fn shares_static_bvh(&self, other: &Accel) -> bool {
        Arc::ptr_eq(&self.flat, &other.flat)
    }

    /// The structure over `instances` of meshes already prepared by `new`, for rays with
    /// times in `shutter` (any time if `None`). The instances that `base` flattened keep its
    /// world-space BVH.
    fn over(meshes: Arc<Vec<TriangleMesh>>, instances: Vec<Instance>, base: Option<&Accel>, shutter: Option<(f64, f64)>) -> Accel {
        let fixed: Vec<Option<Placement>> =
            instances.iter().map(|i| if i.motion.is_animated() || i.deformation.is_some() { None } else { Some(Placement::new(i.motion.at(0.0))) }).collect();
        let mut static_uses = vec![0usize; meshes.len()];
        for (i, inst) in instances.iter().enumerate() {
            if fixed[i].is_some() {
                static_uses[inst.mesh] += 1;
            }
        }
        let mut shared_budget = FLATTEN_SHARED_BUDGET;
        let (mut flat_triangles, mut flat_address, mut top_instances) = (Vec::new(), Vec::new(), Vec::new());
        let mut world = vec![WorldMesh::default(); instances.len()];
        for (i, inst) in instances.iter().enumerate() {
            if let Some(kept) = base.filter(|b| b.world_triangles(i).is_some()) {
                world[i] = kept.world[i].clone();
                continue;
            }
            let mesh = &meshes[inst.mesh];
            let flatten = match fixed[i] {
                _ if inst.visibility.is_some() => false,
                Some(_) if static_uses[inst.mesh] == 1 => true,
                Some(_) if mesh.triangle_count() <= shared_budget => {
                    shared_budget -= mesh.triangle_count();
                    true
                }
                _ => false,
            };
            if flatten {
                let pl = fixed[i].as_ref().unwrap();
                let first = flat_triangles.len();
                for prim in 0..mesh.triangle_count() {
                    flat_triangles.push(mesh.vertices(prim).map(|v| pl.object_to_world.transform_point3(v)));
                    flat_address.push((i as u32, prim as u32));
                }
                world[i] = WorldMesh::new(mesh, pl, &flat_triangles[first..]);
            } else {
                top_instances.push(i as u32);
            }
        }
        let boxes: Vec<Aabb> = top_instances
            .iter()
            .map(|&i| {
                let inst = &instances[i as usize];
                let mesh = &meshes[inst.mesh];
                match (shutter, &inst.deformation) {
                    (Some((a, b)), Some(d)) => inst.motion.swept_bounds_over(&d.bounds_over(mesh, a, b), a, b),
                    (Some((a, b)), None) => inst.motion.swept_bounds_over(&mesh.bounds(), a, b),
                    (None, Some(d)) => inst.motion.swept_bounds(&d.bounds(mesh)),
                    (None, None) => inst.motion.swept_bounds(&mesh.bounds()),
                }
            })
            .collect();
        let fixed_here = FlatTriangles::new(&flat_triangles, flat_address);
        let (flat, resting) = match base {
            Some(b) => (b.flat.clone(), (fixed_here.len() > 0).then_some(fixed_here)),
            None => (Arc::new(fixed_here), None),
        };
        let bounds = boxes.iter().chain(resting.as_ref().map(|f| &f.bounds)).fold(flat.bounds, |b, other| b.union(other));
        let id = NEXT_ACCEL_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Accel { top: Bvh::build(&boxes), top_instances, flat, resting, bounds, meshes, instances, fixed, world, id }
    }

    /// World posing data of a flattened instance (without triangles for other instances).
    #[inline]
    pub(super) fn world_mesh(&self, instance: usize) -> &WorldMesh {
        &self.world[instance]
    }

    /// The world triangles of an instance posed by interpolating them alone (flattened, flat
    /// shaded, without tangents), which vector lanes pose its hits on; `None` for the others.
    pub(crate) fn plain_world_triangles(&self, instance: usize) -> Option<&[WorldTriangle]> {
        let flat = self.world[instance].normals.is_none() && self.meshes[self.instances[instance].mesh].tangents.is_none();
        self.world_triangles(instance).filter(|_| flat)
    }

    /// The world triangles of a flattened instance (which points without a shading frame, as
    /// on lights, are posed on); `None` for the others.
    pub(crate) fn world_triangles(&self, instance: usize) -> Option<&[WorldTriangle]> {
        let world = &self.world[instance];
        (self.fixed[instance].is_some() && !world.triangles.is_empty()).then_some(&world.triangles[..])
    }

    /// The placement of an instance that never moves.
    #[inline]
    pub(super) fn fixed(&self, instance: usize) -> Option<&Placement> {
        self.fixed[instance].as_ref()
    }

    /// This structure's key in the per-thread placement cache.
    #[inline]
    pub(super) fn id(&self) -> u64 {
        self.id
    }

    /// Runs `f` on the placement of an instance at time t (no copy for static instances).
    #[inline]
    pub fn with_placement<R>(&self, instance: usize, time: f64, f: impl FnOnce(&Placement) -> R) -> R {
        match &self.fixed[instance] {
            Some(p) => f(p),
            None => placement::with_cached(self.id, instance, time, || self.instances[instance].motion.at(time), f),
        }
    }

    /// World bounds of an instance at one time (its mesh posed then, if it deforms).
    pub fn instance_bounds(&self, instance: usize, time: f64) -> Aabb {
        let inst = &self.instances[instance];
        let mesh = &self.meshes[inst.mesh];
        let local = match &inst.deformation {
            None => mesh.bounds(),
            Some(d) => d.pose(mesh, time).positions.iter().fold(Aabb::EMPTY, |b, &p| b.union(&Aabb::from_point(p))),
        };
        local.transformed(&inst.motion.at(time))
    }

    /// Bounds of everything over the whole animation.
    pub fn world_bounds(&self) -> Aabb {
        self.bounds
    }

    /// Closest hit along the ray at the ray's time. Inline: it is small, and the path tracer's
    /// row loop calls it for every segment (out of line it cost 1.3 % of a render's
    /// instructions).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let mut best = self.flat.intersect(ray, ray.t_max);
        if let Some(resting) = &self.resting {
            best = resting.intersect(ray, best.map_or(ray.t_max, |h| h.t)).or(best);
        }
        // Scenes that are all flattened (the common static case) skip the top level's setup.
        if self.top.is_empty() {
            best
        } else {
            self.intersect_instances(ray, best)
        }
    }

    /// The closest hit among the instances not flattened, if closer than `best`.
    #[inline(never)]
    fn intersect_instances(&self, ray: &Ray, mut best: Option<Hit>) -> Option<Hit> {
        let t_max = best.map_or(ray.t_max, |h| h.t);
        let mut visit = |leaf: u32, t_max: f32| {
            let inst = self.top_instances[leaf as usize];
            let instance = &self.instances[inst as usize];
            if !instance.shown_at(ray.time) {
                return t_max;
            }
            let (o, d, dt) = self.with_placement(inst as usize, ray.time, |p| to_object_space(&p.world_to_object, ray));
            let mesh = &self.meshes[instance.mesh];
            let hit = match &instance.deformation {
                None => mesh.intersect(o, d, t_max - dt),
                Some(deformation) => deformation.intersect(mesh, o, d, t_max - dt, ray.time),
            };
            match hit {
                Some((prim, h)) => {
                    let t = h.t + dt;
                    best = Some(Hit { instance: inst, prim, b1: h.b1, b2: h.b2, t });
                    t
                }
                None => t_max,
            }
        };
        if self.top_instances.len() <= DIRECT_INSTANCES {
            (0..self.top_instances.len() as u32).fold(t_max, |t_max, leaf| visit(leaf, t_max));
        } else {
            self.top.traverse(ray.o, ray.d, t_max, visit);
        }
        best
    }

    /// Whether anything blocks the open segment (0, t_max) of the ray.
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.flat.bvh.occluded(ray.o, ray.d, ray.t_max)
            || self.resting.as_ref().is_some_and(|f| f.bvh.occluded(ray.o, ray.d, ray.t_max))
            || (!self.top.is_empty() && self.occluded_instances(ray))
    }

    /// Whether an instance not flattened blocks the segment.
    #[inline(never)]
    fn occluded_instances(&self, ray: &Ray) -> bool {
        let blocks = |leaf: u32| {
            let inst = self.top_instances[leaf as usize] as usize;
            let instance = &self.instances[inst];
            if !instance.shown_at(ray.time) {
                return false;
            }
            let (o, d, dt) = self.with_placement(inst, ray.time, |p| to_object_space(&p.world_to_object, ray));
            let mesh = &self.meshes[instance.mesh];
            match &instance.deformation {
                None => mesh.occluded(o, d, ray.t_max - dt),
                Some(deformation) => deformation.occluded(mesh, o, d, ray.t_max - dt, ray.time),
            }
        };
        if self.top_instances.len() <= DIRECT_INSTANCES {
            (0..self.top_instances.len() as u32).any(blocks)
        } else {
            self.top.traverse(ray.o, ray.d, ray.t_max, |leaf, t_max| if blocks(leaf) { -1.0 } else { t_max }) < 0.0
        }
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
