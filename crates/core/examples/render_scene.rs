//! Renders one frame of a glTF scene and prints samples per second (for profiling the core alone).
//! Usage: cargo run --release --example render_scene -- SCENE [WIDTH] [SPP] [THREADS] [FRAME] [frozen|animated] [SHUTTER]
//! (FRAME at 30 fps; `animated` renders the frame through the animated scene, not frozen).

use pathsweep_core::render::{render_frame, with_threads, RenderSettings};
use pathsweep_core::scene::{gltf_import::load_gltf, Scene};
use pathsweep_core::time::TimeDomain;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("scene path");
    let width: u32 = args.get(2).map_or(256, |s| s.parse().unwrap());
    let spp: u32 = args.get(3).map_or(16, |s| s.parse().unwrap());
    let threads: usize = args.get(4).map_or(0, |s| s.parse().unwrap());
    let frame: u32 = args.get(5).map_or(0, |s| s.parse().unwrap());
    let mut scene = Scene::build(load_gltf(path).unwrap_or_else(|e| panic!("{e}")), None).unwrap();
    scene.freeze = args.get(6).is_none_or(|s| s != "animated");
    let shutter: f64 = args.get(7).map_or(0.0, |s| s.parse().unwrap());
    let s = RenderSettings { width, height: width, spp_start: 0, spp_count: spp, max_depth: 8, seed: 0, nee: true, time: TimeDomain::new(30.0, shutter) };
    let t = std::time::Instant::now();
    let r = with_threads(threads, || render_frame(&scene, frame, &s));
    let dt = t.elapsed().as_secs_f64();
    let mean: f64 = r.film.sums.iter().sum::<f64>() / r.film.sums.len() as f64 / spp as f64;
    // FNV-1a over the sums' bits: equal images print equal hashes.
    let hash = r.film.sums.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, v| (h ^ v.to_bits()).wrapping_mul(0x100_0000_01b3));
    println!("{:.3} s, {:.0} samples/s, {:.0} rays/s, mean {mean:.5}, film {hash:016x}", dt, r.samples as f64 / dt, r.rays as f64 / dt);
}
