//! Ray offsets on static geometry far from the origin, where rounding is largest: rays leaving a
//! surface never re-hit it, and a shadow segment between two surfaces that see each other is
//! never blocked by its own ends.

use pathsweep_core::animation::Motion;
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::{Accel, TriangleMesh};
use pathsweep_core::math::{Affine3A, Quat, Vec3};
use pathsweep_core::rng::SequentialRng;

/// Two facing unit-spaced quads (a fine grid each, so many small triangles), rotated and moved
/// `far` away from the origin; static, so they are flattened into the world-space BVH.
fn facing_grids(far: f32) -> Accel {
    let grid = |z: f32, flip: bool| {
        let n = 8;
        let mut positions = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                positions.push(Vec3::new(i as f32 / n as f32 - 0.5, j as f32 / n as f32 - 0.5, z));
            }
        }
        let mut indices = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let k = j * (n + 1) + i;
                let (a, b, c, d) = (k, k + 1, k + n + 2, k + n + 1);
                if flip {
                    indices.push([a, c, b]);
                    indices.push([a, d, c]);
                } else {
                    indices.push([a, b, c]);
                    indices.push([a, c, d]);
                }
            }
        }
        TriangleMesh::new("grid", positions, indices)
    };
    let place = Affine3A::from_scale_rotation_translation(
        Vec3::new(3.0, 0.7, 1.3),
        Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7),
        Vec3::new(far, -0.37 * far, 0.61 * far),
    );
    let instance = |mesh, name: &str| Instance::new(name, mesh, 0, Motion::fixed(place));
    Accel::new(vec![grid(0.0, false), grid(1.0, true)], vec![instance(0, "near"), instance(1, "far")])
}

fn random_point(accel: &Accel, instance: u32, rng: &mut SequentialRng) -> pathsweep_core::geometry::SurfacePoint {
    let tri = accel.meshes[instance as usize].triangle_count() as u64;
    let (mut b1, mut b2) = (rng.next_f32(), rng.next_f32());
    if b1 + b2 > 1.0 {
        b1 = 1.0 - b1;
        b2 = 1.0 - b2;
    }
    accel.pose(instance, (rng.next_u64() % tri) as u32, b1, b2, 0.0)
}

#[test]
fn offsets_hold_far_from_the_origin() {
    for far in [0.0f32, 1e3, 3e4] {
        let accel = facing_grids(far);
        let mut rng = SequentialRng::new(far as u64 + 1);
        let (mut escaped, mut connected) = (0, 0);
        for _ in 0..20_000 {
            let a = random_point(&accel, 0, &mut rng);
            let b = random_point(&accel, 1, &mut rng);
            // The segment between facing points crosses nothing but the gap.
            assert!(!accel.occluded(&a.spawn_ray_to_surface(&b)), "far {far}: segment blocked between {:?} and {:?}", a.p, b.p);
            connected += 1;
            // Leaving either surface away from the other, a ray meets nothing at all.
            for (sp, other) in [(a, b), (b, a)] {
                let mut w = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5).normalize();
                let away = if (other.p - sp.p).dot(sp.ng) > 0.0 { -sp.ng } else { sp.ng };
                if w.dot(away) < 0.0 {
                    w = -w;
                }
                if w.dot(away) < 1e-3 {
                    continue;
                }
                let hit = accel.intersect(&sp.spawn_ray(w));
                assert!(hit.is_none(), "far {far}: ray leaving {:?} along {w:?} hit {hit:?}", sp.p);
                escaped += 1;
            }
        }
        assert!(connected == 20_000 && escaped > 35_000, "far {far}: {connected} {escaped}");
    }
}
