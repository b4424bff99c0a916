//! Ray queries in bulk: the acceleration structure alone, for tools and for measuring it against
//! other renderers' on the same rays.

use crate::geometry::Ray;
use crate::scene::Scene;
use rayon::prelude::*;

/// Rays per rayon task: enough to amortise the task, few enough to balance two cores.
const CHUNK: usize = 4096;

/// The closest hit of ray `ray(i)` at its time, as columns filled in the parallel pass (as
/// arrays for other languages want them; converting a list of hits afterwards, on one thread,
/// capped the scaling on two cores): the hit distance, infinite where nothing is hit, and the
/// instance and primitive, −1 there. Runs on the current rayon pool; every answer depends
/// on its ray only.
pub fn closest_hit_columns(scene: &Scene, ray: impl Fn(usize) -> Ray + Sync, t: &mut [f32], instance: &mut [i64], prim: &mut [i64]) {
    assert!(t.len() == instance.len() && t.len() == prim.len(), "closest_hit_columns: columns of different lengths");
    t.par_iter_mut().zip(instance.par_iter_mut()).zip(prim.par_iter_mut()).enumerate().with_min_len(CHUNK).for_each(|(i, ((t, instance), prim))| {
        let hit = scene.accel.intersect(&ray(i));
        *t = hit.map_or(f32::INFINITY, |h| h.t);
        *instance = hit.map_or(-1, |h| h.instance as i64);
        *prim = hit.map_or(-1, |h| h.prim as i64);
    });
}

/// Whether anything blocks the open segment (0, t_max) of ray `ray(i)` at its time, into `out[i]`.
pub fn occlusions(scene: &Scene, ray: impl Fn(usize) -> Ray + Sync, out: &mut [bool]) {
    out.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, blocked)| *blocked = scene.accel.occluded(&ray(i)));
}
