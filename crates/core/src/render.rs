//! Rendering frames with the path tracer: the unit of work the Python front schedules.
//!
//! Every sample is addressed by (seed, frame, pixel, sample index), so a frame rendered in
//! several passes, on any number of threads, or inside any `--frames` range is the same image.

use crate::camera::Camera;
use crate::film::Film;
use crate::geometry::Ray;
use crate::integrator::path_tracer::{Connection, PathState, Recorder};
use crate::integrator::diffuse_lanes::{self, DiffuseLanes, PlainSurfaces};
use crate::integrator::{LightTracer, PathTracer, SampleStats};
use crate::material::SurfaceBsdf;
use crate::math::{is_finite_rgb, Rgb, Vec2};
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

/// The stream of sample `k` of pixel (x, y) and its primary ray. Always inlined: out of line
/// (as thin LTO's partitioning sometimes leaves it) the camera's placement is evaluated for
/// every sample instead of once per row, about 200 instructions a sample.
#[inline(always)]
fn start_sample(camera: &Camera, s: &RenderSettings, frame: u32, (x, y): (u32, u32), k: u32) -> (IndependentSampler, Ray, Vec2) {
    let mut sampler = IndependentSampler::new(sample_key(s.seed, frame, (y * s.width + x) as u64, k));
    let (film, t) = camera_sample(&mut sampler, x, y, frame, &s.time);
    (sampler, camera.generate_ray(film, t), film)
}

/// The scene frozen over the frame's shutter, when something in it rests while the shutter
/// is open (everything but deforming meshes, for an instant) and freezing would make it faster
/// (`Scene::frozen`): the same image, sooner.
fn frozen_shutter(scene: &Scene, frame: u32, s: &RenderSettings) -> Option<std::sync::Arc<Scene>> {
    let open = s.time.frame_open(frame);
    scene.freeze.then(|| scene.frozen(open, open + s.time.shutter_length())).flatten()
}

/// Path-traced sums for one frame (divide by the total samples per pixel for the image).
/// Runs on the current rayon pool; rows are merged in order, so the result is thread-count free.
pub fn render_frame(scene: &Scene, frame: u32, s: &RenderSettings) -> FrameResult {
    let frozen = frozen_shutter(scene, frame, s);
    let scene = frozen.as_deref().unwrap_or(scene);
    let camera = scene.camera.with_resolution(s.width, s.height);
    let pt = PathTracer { max_depth: s.max_depth, nee: s.nee, ..PathTracer::default() };
    let plain = PlainSurfaces::of(scene);
    let rows: Vec<(Vec<f64>, SampleStats)> = (0..s.height)
        .into_par_iter()
        .map(|y| {
            let mut row = vec![0.0f64; (s.width * 3) as usize];
            let mut stats = SampleStats::default();
            RowPaths { pt: &pt, scene, plain: &plain, camera: &camera, s, frame, y }.render(&mut row, &mut stats);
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

/// Paths of one row in flight together. Each stage (closest hits, vertices, shadow rays) runs
/// for all of them before the next, so the same code runs in long stretches, which the branch
/// predictor and the instruction cache reward: the Cornell box renders 4–8 % faster on one
/// thread, 11–16 % on two, than tracing each path to its end. 64 paths measured as fast as 256
/// and faster than 16.
const PATHS_IN_FLIGHT: usize = diffuse_lanes::LANES;

/// One path in flight: pixel `x` of the row renders its samples one after another, so each
/// pixel's sum adds its samples in index order, exactly as tracing them one by one would.
struct Lane {
    path: PathState,
    sampler: IndependentSampler,
    x: u32,
    /// The sample being traced.
    k: u32,
    sum: [f64; 3],
}

struct RowPaths<'a> {
    pt: &'a PathTracer,
    scene: &'a Scene,
    plain: &'a PlainSurfaces<'a>,
    camera: &'a Camera,
    s: &'a RenderSettings,
    frame: u32,
    y: u32,
}

impl<'a> RowPaths<'a> {
    /// Always inlined, like `start_sample` (same reason).
    #[inline(always)]
    fn lane(&self, x: u32, k: u32, sum: [f64; 3]) -> Lane {
        let (sampler, ray, _) = start_sample(self.camera, self.s, self.frame, (x, self.y), k);
        Lane { path: PathState::new(ray), sampler, x, k, sum }
    }

    /// Writes every pixel's sums over the pass's samples into `row` (three channels per pixel).
    fn render(&self, row: &mut [f64], stats: &mut SampleStats) {
        let (s, scene, accel) = (self.s, self.scene, &self.scene.accel);
        // Decided once: most scenes have no cut-out surface, and their queries go straight to
        // the acceleration structure.
        let cutouts = scene.has_cutouts();
        let end = s.spp_start + s.spp_count;
        if s.spp_count == 0 || s.max_depth == 0 {
            return;
        }
        let mut lanes: Vec<Lane> = (0..s.width.min(PATHS_IN_FLIGHT as u32)).map(|x| self.lane(x, s.spp_start, [0.0; 3])).collect();
        let mut next_pixel = lanes.len() as u32;
        let mut hits = [None; PATHS_IN_FLIGHT];
        let mut connections: [Option<Connection>; PATHS_IN_FLIGHT] = [None; PATHS_IN_FLIGHT];
        let mut goes_on = [false; PATHS_IN_FLIGHT];
        let mut diffuse = DiffuseLanes::new();
        while !lanes.is_empty() {
            for (lane, hit) in lanes.iter().zip(hits.iter_mut()) {
                *hit = if cutouts { scene.intersect(&lane.path.ray) } else { accel.intersect(&lane.path.ray) };
            }
            stats.rays += lanes.len() as u64;
            // Paths on Lambertian surfaces scatter together in vector lanes, the others one by one.
            diffuse.clear();
            for (i, lane) in lanes.iter_mut().enumerate() {
                goes_on[i] = false;
                if let Some(hit) = &hits[i] {
                    if diffuse.take_hit(i, &lane.path, lane.sampler.key(), hit, self.plain, self.pt) {
                        continue;
                    }
                }
                let Some(vertex) = self.pt.arrive(self.scene, &mut lane.path, hits[i], None) else { continue };
                match &*vertex.bsdf {
                    SurfaceBsdf::Lambert(lambert) if self.pt.nee => diffuse.push(i, &lane.path, lane.sampler.key(), &vertex, lambert),
                    _ => goes_on[i] = self.pt.scatter(self.scene, &mut lane.path, vertex, &mut lane.sampler, &mut connections[i], None),
                }
            }
            if !diffuse.is_empty() {
                diffuse.scatter(self.pt, self.scene);
                for j in 0..diffuse.len() {
                    let i = diffuse.lane(j);
                    goes_on[i] = diffuse.apply(j, &mut lanes[i].path, &mut connections[i]);
                }
            }
            for (lane, connection) in lanes.iter_mut().zip(connections.iter_mut()) {
                if let Some(c) = connection.take() {
                    stats.rays += 1;
                    let visible = !if cutouts { scene.occluded(&c.shadow) } else { accel.occluded(&c.shadow) };
                    self.pt.connect(&mut lane.path, c, visible, None);
                }
            }
            // Finished paths add their estimate to their pixel and start its next sample, or the
            // next pixel's first; lanes with nothing left leave (the order of lanes is free).
            let mut i = 0;
            while i < lanes.len() {
                if goes_on[i] {
                    i += 1;
                    continue;
                }
                let lane = &mut lanes[i];
                let c = lane.path.l;
                if is_finite_rgb(c) {
                    lane.sum[0] += c.x as f64;
                    lane.sum[1] += c.y as f64;
                    lane.sum[2] += c.z as f64;
                } else {
                    stats.invalid += 1;
                }
                if lane.k + 1 < end {
                    *lane = self.lane(lane.x, lane.k + 1, lane.sum);
                    i += 1;
                    continue;
                }
                let x = lane.x as usize * 3;
                row[x..x + 3].copy_from_slice(&lane.sum);
                if next_pixel < s.width {
                    *lane = self.lane(next_pixel, s.spp_start, [0.0; 3]);
                    next_pixel += 1;
                    i += 1;
                } else {
                    lanes.swap_remove(i);
                    goes_on[i] = goes_on[lanes.len()];
                }
            }
        }
    }
}

/// Light paths are traced in blocks, each by one thread into its own list of deposits, and the
/// blocks' deposits are added to the film in block order, so the image does not depend on the
/// thread count. A round of `LIGHT_BLOCKS_PER_ROUND` blocks is in flight at a time, which bounds
/// the memory the lists take (a few MB).
const LIGHT_PATH_BLOCK: u64 = 1024;
const LIGHT_BLOCKS_PER_ROUND: u64 = 64;
/// The `sample` field of light paths' stream keys (their `unit` is the path's index in the
/// frame), apart from every camera sample's.
const LIGHT_PATH_STREAM: u32 = u32::MAX;

/// Light-traced sums for one frame, on the path tracer's scale: a pass of `spp_count` traces
/// `spp_count` light paths per pixel, and the sums divided by the total samples per pixel are
/// the image. Light path i of the frame (counting from the first pass) always has the same
/// random numbers, so passes and threads split the work without changing it.
pub fn render_frame_light_traced(scene: &Scene, frame: u32, s: &RenderSettings) -> FrameResult {
    let frozen = frozen_shutter(scene, frame, s);
    let scene = frozen.as_deref().unwrap_or(scene);
    let camera = scene.camera.with_resolution(s.width, s.height);
    let tracer = LightTracer { max_depth: s.max_depth, ..LightTracer::default() };
    let pixels = s.width as u64 * s.height as u64;
    let (first, count) = (s.spp_start as u64 * pixels, s.spp_count as u64 * pixels);
    // N paths make the image Σ deposits / N; the sums are divided by the samples per pixel.
    let scale = 1.0 / pixels as f32;
    let blocks = count.div_ceil(LIGHT_PATH_BLOCK);
    let mut film = Film::new(s.width, s.height);
    let (mut rays, mut invalid) = (0u64, 0u64);
    for round in (0..blocks).step_by(LIGHT_BLOCKS_PER_ROUND as usize) {
        let lists: Vec<(Vec<(Vec2, Rgb)>, SampleStats)> = (round..blocks.min(round + LIGHT_BLOCKS_PER_ROUND))
            .into_par_iter()
            .map(|b| {
                let mut deposits = Vec::new();
                let mut stats = SampleStats::default();
                let mut dropped = 0;
                for i in b * LIGHT_PATH_BLOCK..count.min((b + 1) * LIGHT_PATH_BLOCK) {
                    let mut sampler = IndependentSampler::new(StreamKey { seed: s.seed, iteration: 0, frame, unit: first + i, sample: LIGHT_PATH_STREAM });
                    let time = s.time.sample_time(frame, sampler.get(dims::TIME));
                    tracer.trace(scene, &camera, time, &mut sampler, &mut stats, &mut |p, c| {
                        if is_finite_rgb(c) {
                            deposits.push((p, c * scale));
                        } else {
                            dropped += 1;
                        }
                    });
                }
                stats.invalid += dropped;
                (deposits, stats)
            })
            .collect();
        for (deposits, stats) in lists {
            for (p, c) in deposits {
                film.splat(p, c);
            }
            rays += stats.rays;
            invalid += stats.invalid;
        }
    }
    FrameResult { film, rays, samples: count, invalid }
}

/// Samples paths for one pixel and returns their records (the seeds of energy redistribution).
pub fn sample_pixel_paths(scene: &Scene, camera: &Camera, frame: u32, x: u32, y: u32, s: &RenderSettings) -> Vec<PathRecord> {
    let pt = PathTracer { max_depth: s.max_depth, nee: s.nee, ..PathTracer::default() };
    let mut records: Vec<PathRecord> = Vec::new();
    let mut stats = SampleStats::default();
    for k in s.spp_start..s.spp_start + s.spp_count {
        let (mut sampler, ray, film) = start_sample(camera, s, frame, (x, y), k);
        let mut recorder = Recorder::new(&mut records, camera, film, frame, ray.time - s.time.frame_open(frame), &ray);
        pt.radiance(scene, ray, &mut sampler, &mut stats, Some(&mut recorder));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::gltf_import::load_gltf;

    /// The pixel sums `render_frame` gives by tracing a row's paths together are bit for bit the
    /// sums of tracing each sample to its end, in sample order: for the glass, diffuse and
    /// emissive surfaces of the static Cornell box and the moving sphere and camera of the demo
    /// scene (shutter open), with and without NEE, for a pass that starts mid-way, and for
    /// Lambertian surfaces tinted by vertex colours (which the vector lanes must leave alone).
    #[test]
    fn rows_in_flight_sum_what_single_paths_sum() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/");
        for (file, frame, shutter, nee, spp_start, max_depth) in
            [("cornell_static.gltf", 0, 0.0, true, 0, 8), ("cornell.gltf", 31, 0.5, true, 3, 6), ("cornell.gltf", 7, 0.0, false, 0, 5), ("../tests/data/gltf/vertex_colors.gltf", 0, 0.0, true, 0, 4)]
        {
            let scene = Scene::build(load_gltf(&format!("{dir}{file}")).unwrap(), None).unwrap();
            // Wider than PATHS_IN_FLIGHT, so lanes move on to later pixels and leave at the end.
            let s = RenderSettings { width: 70, height: 3, spp_start, spp_count: 5, max_depth, seed: 9, nee, time: TimeDomain::new(24.0, shutter) };
            let got = render_frame(&scene, frame, &s);
            let camera = scene.camera.with_resolution(s.width, s.height);
            let pt = PathTracer { max_depth, nee, ..PathTracer::default() };
            let mut stats = SampleStats::default();
            for y in 0..s.height {
                for x in 0..s.width {
                    let mut sum = [0.0f64; 3];
                    for k in spp_start..spp_start + s.spp_count {
                        let (mut sampler, ray, _) = start_sample(&camera, &s, frame, (x, y), k);
                        let c = pt.radiance(&scene, ray, &mut sampler, &mut stats, None);
                        if is_finite_rgb(c) {
                            sum = [sum[0] + c.x as f64, sum[1] + c.y as f64, sum[2] + c.z as f64];
                        }
                    }
                    let i = ((y * s.width + x) * 3) as usize;
                    assert_eq!(&got.film.sums[i..i + 3], &sum[..], "{file} pixel ({x}, {y})");
                }
            }
            assert_eq!(got.rays, stats.rays, "{file}: rays counted");
            assert!(got.film.sums.iter().any(|&v| v > 0.0), "{file}: an image that is not black");
        }
    }
}
