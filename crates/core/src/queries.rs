//! Ray queries in bulk: the acceleration structure alone, for tools and for measuring it against
//! other renderers' on the same rays.

use crate::geometry::{Hit, Ray};
use crate::scene::Scene;
use rayon::prelude::*;

/// Rays per rayon task: enough to amortise the task, few enough to balance two cores.
const CHUNK: usize = 4096;

/// The closest hit of ray `ray(i)` at its time, or `None`, into `out[i]`. Runs on the current
/// rayon pool; every answer depends on its ray only.
pub fn closest_hits(scene: &Scene, ray: impl Fn(usize) -> Ray + Sync, out: &mut [Option<Hit>]) {
    out.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, hit)| *hit = scene.accel.intersect(&ray(i)));
}

/// Whether anything blocks the open segment (0, t_max) of ray `ray(i)` at its time, into `out[i]`.
pub fn occlusions(scene: &Scene, ray: impl Fn(usize) -> Ray + Sync, out: &mut [bool]) {
    out.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, blocked)| *blocked = scene.accel.occluded(&ray(i)));
}
