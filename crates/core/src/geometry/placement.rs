//! An instance's placement in the world at one time, with what posing and ray transforms derive
//! from it. Static instances keep theirs for good; animated ones are evaluated per time and kept
//! in a per-thread cache, because every ray of a path shares the path's time.

use crate::math::{Affine3A, Mat3A, Vec3A};

#[derive(Clone, Copy, Debug)]
pub struct Placement {
    pub object_to_world: Affine3A,
    pub world_to_object: Affine3A,
    /// Entry-wise |linear part| of object→world, for the rounding-error bounds of posed points.
    pub abs_linear: Mat3A,
    pub abs_translation: Vec3A,
    /// Inverse transpose of the linear part: carries normals to world space.
    pub normal_matrix: Mat3A,
    /// Whether the linear part has a negative determinant (a mirroring): glTF then turns the
    /// winding that marks front faces from counter-clockwise to clockwise.
    pub mirrors: bool,
}

impl Placement {
    pub fn new(object_to_world: Affine3A) -> Placement {
        let world_to_object = object_to_world.inverse();
        let m = object_to_world.matrix3;
        Placement {
            object_to_world,
            world_to_object,
            abs_linear: Mat3A::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs()),
            abs_translation: object_to_world.translation.abs(),
            normal_matrix: world_to_object.matrix3.transpose(),
            mirrors: m.determinant() < 0.0,
        }
    }
}

/// One thread's placements of animated instances, valid for one (structure, time).
struct Cache {
    owner: u64,
    time_bits: u64,
    entries: Vec<(usize, Placement)>,
}

thread_local! {
    static CACHE: std::cell::RefCell<Cache> =
        const { std::cell::RefCell::new(Cache { owner: u64::MAX, time_bits: 0, entries: Vec::new() }) };
}

/// Runs `f` on the placement of animated `instance` of structure `owner` at `time`, computing
/// it with `evaluate` only on a miss of this thread's cache.
#[inline]
pub fn with_cached<R>(owner: u64, instance: usize, time: f64, evaluate: impl FnOnce() -> Affine3A, f: impl FnOnce(&Placement) -> R) -> R {
    CACHE.with(|c| {
        let mut c = c.borrow_mut();
        if c.owner != owner || c.time_bits != time.to_bits() {
            c.owner = owner;
            c.time_bits = time.to_bits();
            c.entries.clear();
        }
        // Only the animated instances this path has met: a short list.
        let slot = match c.entries.iter().position(|(i, _)| *i == instance) {
            Some(k) => k,
            None => {
                c.entries.push((instance, Placement::new(evaluate())));
                c.entries.len() - 1
            }
        };
        f(&c.entries[slot].1)
    })
}
