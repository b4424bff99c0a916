//! Leaving a surface: ray origins pushed past a posed point's error box.

use super::ray::Ray;
use crate::math::{gamma, Vec3};

/// The origin rule of one surface point, with its distance evaluated once: a path vertex spawns
/// its shadow ray and its continuation ray from the same point, and the compiler does not merge
/// the two evaluations.
#[derive(Clone, Copy, Debug)]
pub struct Offset {
    p: Vec3,
    n: Vec3,
    d: f32,
}

/// Where shadow segments stop, in units of the segment: just short of the far end, so the target
/// surface itself is not counted as a blocker.
pub const SEGMENT_END: f32 = 1.0 - 1e-4;

impl Offset {
    /// Origins leave `p` along the geometric normal `ng`, to the side the ray goes, by the error
    /// box's extent along the normal (pbrt-v4's offset). Symmetric: the same rule is used at both
    /// ends of a segment.
    ///
    /// pbrt then steps each coordinate one float further out, because rounding p + offset may
    /// fall short; instead the distance is enlarged by what that rounding can lose along the
    /// unit normal, at most (ε/2)·(|n|·|p|) plus ε of the distance itself (γ's cover it with
    /// room for the rounding of the bound), which costs a few multiplies instead of bit steps.
    #[inline]
    pub fn new(p: Vec3, p_error: Vec3, ng: Vec3) -> Self {
        let abs_n = ng.abs();
        let d = abs_n.dot(p_error) * (1.0 + gamma(4)) + abs_n.dot(p.abs()) * gamma(2);
        Offset { p, n: ng, d }
    }

    /// The origin of a ray leaving towards `w`.
    #[inline]
    pub fn origin(&self, w: Vec3) -> Vec3 {
        if w.dot(self.n) < 0.0 {
            self.p - self.n * self.d
        } else {
            self.p + self.n * self.d
        }
    }

    #[inline]
    pub fn ray(&self, w: Vec3, time: f64) -> Ray {
        Ray::new(self.origin(w), w, time)
    }

    /// A shadow ray segment to `target` (not a surface: not offset).
    #[inline]
    pub fn segment_to(&self, target: Vec3, time: f64) -> Ray {
        let o = self.origin(target - self.p);
        Ray::segment(o, target - o, SEGMENT_END, time)
    }

    /// A shadow ray segment to another surface point, offset at both ends.
    #[inline]
    pub fn segment_to_surface(&self, other: &Offset, time: f64) -> Ray {
        let o = self.origin(other.p - self.p);
        let t = other.origin(o - other.p);
        Ray::segment(o, t - o, SEGMENT_END, time)
    }
}
