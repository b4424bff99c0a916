//! Rendering frames with the path tracer: the unit of work the Python front schedules.
//!
//! Every sample is addressed by (seed, frame, pixel, sample index), so a frame rendered in
//! several passes, on any number of threads, or inside any `--frames` range is the same image.

use crate::camera::Camera;
use crate::film::Film;
use crate::integrator::{PathTracer, SampleStats};
use crate::math::{is_finite_rgb, Vec2};
use crate::path::PathRecord;
use crate::rng::{dims, IndependentSampler, Sampler, StreamKey};
use crate::scene::Scene;
use crate::time::TimeDomain;
use rayon::prelude::*;

#[derive(Clone, Copy, Debug)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// First sample index of this pass and the number of samples per pixel in it.
    pub spp_start: u32,
    pub spp_count: u32,
    pub max_depth: u32,
    pub seed: u64,
    pub nee: bool,
    pub time: TimeDomain,
}

#[derive(Clone, Debug)]
pub struct FrameResult {
    pub film: Film,
    pub rays: u64,
    pub samples: u64,
    pub invalid: u64,
}

fn sample_key(seed: u64, frame: u32, pixel: u64, sample: u32) -> StreamKey {
    StreamKey { seed, iteration: 0, frame, unit: pixel, sample }
}

/// The film position and time of one camera sample.
fn camera_sample(sampler: &mut impl Sampler, x: u32, y: u32, frame: u32, time: &TimeDomain) -> (Vec2, f64) {
    let (u0, u1) = sampler.get2(dims::FILM);
    let film = Vec2::new(x as f32 + u0, y as f32 + u1);
    (film, time.sample_time(frame, sampler.get(dims::TIME)))
}

/// One camera sample of pixel (x, y): its stream, film position, time and radiance estimate.
#[allow(clippy::too_many_arguments)]
fn trace_sample(
    pt: &PathTracer,
    scene: &Scene,
    camera: &Camera,
    s: &RenderSettings,
    frame: u32,
    (x, y): (u32, u32),
    k: u32,
    stats: &mut SampleStats,
    records: Option<&mut Vec<PathRecord>>,
) -> crate::math::Rgb {
    let mut sampler = IndependentSampler::new(sample_key(s.seed, frame, (y * s.width + x) as u64, k));
    let (film, t) = camera_sample(&mut sampler, x, y, frame, &s.time);
    let ray = camera.generate_ray(film, t);
    let sink = records.map(|r| (r as &mut dyn crate::integrator::path_tracer::PathSink, film, frame, t - s.time.frame_open(frame)));
    pt.radiance(scene, ray, &mut sampler, stats, sink)
}

/// Path-traced sums for one frame (divide by the total samples per pixel for the image).
/// Runs on the current rayon pool; rows are merged in order, so the result is thread-count free.
pub fn render_frame(scene: &Scene, frame: u32, s: &RenderSettings) -> FrameResult {
    let camera = scene.camera.with_resolution(s.width, s.height);
    let pt = PathTracer { max_depth: s.max_depth, nee: s.nee, ..PathTracer::default() };
    let rows: Vec<(Vec<f64>, SampleStats)> = (0..s.height)
        .into_par_iter()
        .map(|y| {
            let mut row = vec![0.0f64; (s.width * 3) as usize];
            let mut stats = SampleStats::default();
            for x in 0..s.width {
                let mut acc = [0.0f64; 3];
                for k in s.spp_start..s.spp_start + s.spp_count {
                    let c = trace_sample(&pt, scene, &camera, s, frame, (x, y), k, &mut stats, None);
                    if is_finite_rgb(c) {
                        acc[0] += c.x as f64;
                        acc[1] += c.y as f64;
                        acc[2] += c.z as f64;
                    } else {
                        stats.invalid += 1;
                    }
                }
                row[(x * 3) as usize..(x * 3 + 3) as usize].copy_from_slice(&acc);
            }
            (row, stats)
        })
        .collect();
    let mut film = Film::new(s.width, s.height);
    let (mut rays, mut invalid) = (0u64, 0u64);
    for (y, (row, st)) in rows.into_iter().enumerate() {
        let off = y * (s.width * 3) as usize;
        film.sums[off..off + row.len()].copy_from_slice(&row);
        rays += st.rays;
        invalid += st.invalid;
    }
    FrameResult { film, rays, samples: s.width as u64 * s.height as u64 * s.spp_count as u64, invalid }
}

/// Samples paths for one pixel and returns their records (the seeds of energy redistribution).
pub fn sample_pixel_paths(scene: &Scene, camera: &Camera, frame: u32, x: u32, y: u32, s: &RenderSettings) -> Vec<PathRecord> {
    let pt = PathTracer { max_depth: s.max_depth, nee: s.nee, ..PathTracer::default() };
    let mut records: Vec<PathRecord> = Vec::new();
    let mut stats = SampleStats::default();
    for k in s.spp_start..s.spp_start + s.spp_count {
        trace_sample(&pt, scene, camera, s, frame, (x, y), k, &mut stats, Some(&mut records));
    }
    records
}

/// Runs `f` on a rayon pool with `threads` workers (0 = all cores), reusing pools by size.
pub fn with_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    if threads == 0 {
        return f();
    }
    let pool = {
        let mut pools = POOLS.get_or_init(|| Mutex::new(HashMap::new())).lock().unwrap();
        pools
            .entry(threads)
            .or_insert_with(|| Arc::new(rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool")))
            .clone()
    };
    pool.install(f)
}
