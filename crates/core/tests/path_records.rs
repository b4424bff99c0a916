//! Path records: what the path tracer adds to a pixel is the sum of the paths it records.

use crate::common;

use pathsweep_core::path::VertexKind;
use pathsweep_core::render::{render_frame, sample_pixel_paths, RenderSettings};
use pathsweep_core::time::TimeDomain;

#[test]
fn recorded_paths_sum_to_the_pixel_estimate() {
    let scene = common::furnace_sphere(0.7, 1.0);
    let s = RenderSettings { width: 8, height: 8, spp_start: 0, spp_count: 16, max_depth: 6, seed: 21, nee: true, time: TimeDomain::new(30.0, 0.0) };
    let image = render_frame(&scene, 2, &s);
    let camera = scene.camera.with_resolution(8, 8);
    for (x, y) in [(0u32, 0u32), (3, 5), (7, 7)] {
        let records = sample_pixel_paths(&scene, &camera, 2, x, y, &s);
        assert!(!records.is_empty());
        let sum: f64 = records.iter().map(|r| r.estimate.x as f64).sum();
        let pixel = image.film.sums[((y * 8 + x) * 3) as usize];
        assert!((sum - pixel).abs() < 1e-4 * pixel.abs().max(1.0), "pixel ({x},{y}): records {sum} vs film {pixel}");
        for r in &records {
            let sig = r.signature();
            assert!(sig.starts_with('L') && sig.ends_with('E'), "{sig}");
            assert!(sig.len() <= 7, "at most max_depth segments: {sig}");
            assert!(r.vertices.iter().skip(1).all(|v| v.surface.is_some()));
            assert_eq!(r.vertices[0].kind, VertexKind::Eye);
            assert!((r.film.x - x as f32).abs() <= 1.0 && (r.film.y - y as f32).abs() <= 1.0);
            assert_eq!(r.frame, 2);
        }
        // Both light sampling (MIS weight < 1) and emitter hits appear.
        assert!(records.iter().any(|r| r.mis_weight < 1.0));
    }
}
