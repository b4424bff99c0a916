use crate::math::Vec3;

/// A ray at a moment of the animation. `d` need not be unit length; distances are in units of `d`.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub t_max: f32,
    /// Seconds on the animation clock.
    pub time: f64,
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3, time: f64) -> Self {
        Ray { o, d, t_max: f32::INFINITY, time }
    }
    pub fn segment(o: Vec3, d: Vec3, t_max: f32, time: f64) -> Self {
        Ray { o, d, t_max, time }
    }
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}
