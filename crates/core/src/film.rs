//! Film accumulators: float64 sums that merge by addition in a fixed order.
//!
//! Path tracing adds each sample to the pixel its film position falls in (box filter); MCMC
//! integrators splat deposits at continuous positions. Both land in the same sums.

use crate::math::{Rgb, Vec2};

#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Row-major, row 0 at the top, RGB interleaved.
    pub sums: Vec<f64>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Film { width, height, sums: vec![0.0; (width * height * 3) as usize] }
    }

    #[inline]
    pub fn add_pixel(&mut self, x: u32, y: u32, c: Rgb) {
        let i = ((y * self.width + x) * 3) as usize;
        self.sums[i] += c.x as f64;
        self.sums[i + 1] += c.y as f64;
        self.sums[i + 2] += c.z as f64;
    }

    /// Deposits at a continuous film position with the box filter (the pixel it falls in).
    pub fn splat(&mut self, film: Vec2, c: Rgb) {
        if film.x < 0.0 || film.y < 0.0 {
            return;
        }
        let (x, y) = (film.x as u32, film.y as u32);
        if x < self.width && y < self.height {
            self.add_pixel(x, y, c);
        }
    }

    pub fn merge(&mut self, other: &Film) {
        assert_eq!((self.width, self.height), (other.width, other.height));
        for (a, b) in self.sums.iter_mut().zip(&other.sums) {
            *a += *b;
        }
    }

    /// The image: sums scaled by `scale` (1/spp for path tracing), as f32 RGB.
    pub fn scaled(&self, scale: f64) -> Vec<f32> {
        self.sums.iter().map(|v| (v * scale) as f32).collect()
    }
}
