//! The one place that maps frames and shutter offsets to time on the animation clock.
//!
//! Frame k opens at t_k = k / fps and stays open for `shutter / fps` seconds. A shutter of 0 is an
//! instant per frame. The MCMC work uses the concatenated shutter coordinate of the notes (§1.2):
//! σ = k·ΔT + τ for ΔT > 0, or σ = k for ΔT = 0.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeDomain {
    pub fps: f64,
    /// Fraction of the frame period during which the shutter is open, in [0, 1].
    pub shutter: f64,
}

impl TimeDomain {
    pub fn new(fps: f64, shutter: f64) -> Self {
        TimeDomain { fps, shutter }
    }

    /// Time when frame k's shutter opens.
    pub fn frame_open(&self, frame: u32) -> f64 {
        frame as f64 / self.fps
    }

    /// ΔT: the shutter length in seconds.
    pub fn shutter_length(&self) -> f64 {
        self.shutter / self.fps
    }

    /// A time inside frame k's shutter interval for a uniform u in [0, 1).
    pub fn sample_time(&self, frame: u32, u: f32) -> f64 {
        self.frame_open(frame) + u as f64 * self.shutter_length()
    }

    /// The time of (frame, τ).
    pub fn time(&self, frame: u32, tau: f64) -> f64 {
        self.frame_open(frame) + tau
    }

    /// Concatenated shutter coordinate σ of (frame, τ).
    pub fn sigma(&self, frame: u32, tau: f64) -> f64 {
        let dt = self.shutter_length();
        if dt > 0.0 {
            frame as f64 * dt + tau
        } else {
            frame as f64
        }
    }

    /// Inverse of [`Self::sigma`]: (frame, τ).
    pub fn from_sigma(&self, sigma: f64) -> (u32, f64) {
        let dt = self.shutter_length();
        if dt > 0.0 {
            let q = sigma / dt;
            let mut k = q.floor();
            // σ = k·ΔT exactly can divide to k − ε; that instant opens frame k, not closes k − 1.
            if (k + 1.0 - q) < 1e-9 * q.max(1.0) {
                k += 1.0;
            }
            let k = k.max(0.0);
            (k as u32, (sigma - k * dt).max(0.0))
        } else {
            (sigma.round().max(0.0) as u32, 0.0)
        }
    }

    /// The interval [open, close] of frame k.
    pub fn interval(&self, frame: u32) -> (f64, f64) {
        let t0 = self.frame_open(frame);
        (t0, t0 + self.shutter_length())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn sigma_round_trip() {
        let td = TimeDomain::new(24.0, 0.5);
        for k in [0u32, 1, 7, 100] {
            for tau in [0.0, 0.25 * td.shutter_length(), 0.99 * td.shutter_length()] {
                let (k2, tau2) = td.from_sigma(td.sigma(k, tau));
                assert_eq!(k, k2);
                assert!((tau - tau2).abs() < 1e-12);
            }
        }
        let still = TimeDomain::new(30.0, 0.0);
        assert_eq!(still.from_sigma(still.sigma(5, 0.0)), (5, 0.0));
        assert_eq!(still.sample_time(3, 0.7), 0.1);
    }
}
