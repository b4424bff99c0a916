//! The path tracer against closed-form answers.
//!
//! Inside a closed enclosure whose walls all emit L_e and reflect with Lambert albedo ρ, the
//! radiance is the same everywhere: with paths of at most D segments it is L_e·Σ_{k<D} ρ^k.
//! A missing cosine, a wrong pdf or a wrong MIS weight changes that value.

use crate::common;

use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::time::TimeDomain;

fn settings(spp: u32, max_depth: u32, nee: bool, seed: u64) -> RenderSettings {
    RenderSettings { width: 16, height: 16, spp_start: 0, spp_count: spp, max_depth, seed, nee, time: TimeDomain::new(30.0, 0.0) }
}

/// Mean and standard error over pixels of a rendered frame (pixels are independent estimates).
fn mean_and_stderr(sums: &[f64], spp: u32) -> (f64, f64) {
    let vals: Vec<f64> = sums.chunks(3).map(|c| (c[0] + c[1] + c[2]) / 3.0 / spp as f64).collect();
    let n = vals.len() as f64;
    let mean = vals.iter().sum::<f64>() / n;
    let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn expected(le: f64, rho: f64, depth: u32) -> f64 {
    (0..depth).map(|k| le * rho.powi(k as i32)).sum()
}

fn check(rho: f32, le: f32, depth: u32, nee: bool, spp: u32) {
    let scene = common::furnace_sphere(rho, le);
    let r = render_frame(&scene, 0, &settings(spp, depth, nee, 11));
    let (m, se) = mean_and_stderr(&r.film.sums, spp);
    let e = expected(le as f64, rho as f64, depth);
    let z = (m - e) / se.max(1e-12);
    assert!(z.abs() < 4.0, "rho {rho} depth {depth} nee {nee}: mean {m:.5} expected {e:.5} (z = {z:.2}, se {se:.2e})");
    // The test must be able to see a 2% bias (e.g. a wrong pdf normalisation).
    assert!(se < 0.005 * e, "standard error {se} too large to be meaningful");
}

#[test]
fn emitters_only_at_depth_one() {
    check(0.5, 1.0, 1, true, 4);
    check(0.5, 1.0, 1, false, 4);
}

#[test]
fn direct_lighting_with_and_without_nee() {
    check(0.5, 1.0, 2, true, 64);
    check(0.5, 1.0, 2, false, 64);
}

#[test]
fn multiple_bounces_with_roulette() {
    check(0.8, 0.5, 12, true, 128);
    check(0.8, 0.5, 12, false, 128);
}

#[test]
fn same_image_whatever_the_thread_count_and_passes() {
    let scene = common::furnace_sphere(0.6, 1.0);
    let one = pathsweep_core::render::with_threads(1, || render_frame(&scene, 3, &settings(8, 6, true, 5)));
    let two = pathsweep_core::render::with_threads(2, || render_frame(&scene, 3, &settings(8, 6, true, 5)));
    assert_eq!(one.film.sums, two.film.sums);
    // Two passes of 4 samples add up to one pass of 8.
    let mut a = render_frame(&scene, 3, &RenderSettings { spp_count: 4, ..settings(8, 6, true, 5) });
    let b = render_frame(&scene, 3, &RenderSettings { spp_start: 4, spp_count: 4, ..settings(8, 6, true, 5) });
    a.film.merge(&b.film);
    for (x, y) in a.film.sums.iter().zip(&one.film.sums) {
        assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0));
    }
}
