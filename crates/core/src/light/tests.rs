//! χ² goodness of fit and closed-form checks for every light sampling routine.

use super::area::AreaLight;
use super::environment::Environment;
use super::punctual::{DirectionalLight, PunctualLight};
use super::{Light, LightSampler};
use crate::animation::Motion;
use crate::geometry::accel::Instance;
use crate::geometry::{Accel, TriangleMesh};
use crate::material::chi2::{chi2_test, sidak_level, Chi2Config};
use crate::math::{Affine3A, Quat, Rgb, Vec2, Vec3};

const TESTS: usize = 9;

fn level() -> f64 {
    sidak_level(0.01, TESTS)
}

/// Two emissive meshes: a tilted quad and a small triangle, one of them turned by its transform.
fn two_lights() -> (Accel, LightSampler) {
    let quad = TriangleMesh::new(
        "quad",
        vec![Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(-1.0, 0.0, 1.0)],
        vec![[0, 2, 1], [0, 3, 2]],
    );
    let tri = TriangleMesh::new("tri", vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.6, 0.0, 0.0), Vec3::new(0.0, 0.9, 0.0)], vec![[0, 1, 2]]);
    let instances = vec![
        Instance::new("quad", 0, 0, Motion::fixed(Affine3A::from_rotation_translation(Quat::from_rotation_x(0.3), Vec3::new(0.0, 2.0, 0.0)))),
        Instance::new(
            "tri",
            1,
            0,
            Motion::fixed(Affine3A::from_scale_rotation_translation(Vec3::new(2.0, 1.0, 1.0), Quat::from_rotation_y(0.7), Vec3::new(1.5, -0.5, 0.5))),
        ),
    ];
    let accel = Accel::new(vec![quad, tri], instances);
    let lights = vec![
        Light::Area(AreaLight::new(&accel, 0, Rgb::splat(1.0), false, None)),
        Light::Area(AreaLight::new(&accel, 1, Rgb::splat(3.0), true, None)),
    ];
    let sampler = LightSampler::new(lights, vec![1.0, 0.7], 2);
    (accel, sampler)
}

/// Pearson χ² of observed against expected counts, pooling cells expected below 5.
fn pearson(observed: &[f64], expected: &[f64]) -> (f64, usize) {
    let (mut stat, mut k, mut po, mut pe) = (0.0, 0, 0.0, 0.0);
    for (&o, &e) in observed.iter().zip(expected) {
        assert!(e > 0.0 || o == 0.0, "{o} samples in a cell of zero probability");
        if e < 5.0 {
            po += o;
            pe += e;
        } else {
            stat += (o - e) * (o - e) / e;
            k += 1;
        }
    }
    if pe > 0.0 {
        stat += (po - pe) * (po - pe) / pe;
        k += 1;
    }
    (stat, k - 1)
}

#[test]
fn area_light_points_follow_their_area_pdf() {
    // χ² over (light, triangle, barycentric cell). The claimed density is selection pmf × the
    // triangle's share × uniform area; a k×k grid over (b1, b2) cuts the triangle into full cells
    // and half cells on the diagonal, whose exact masses are known. Together with the solid-angle
    // test below this checks area sampling and the area → solid angle conversion.
    let (accel, lights) = two_lights();
    let p = Vec3::new(0.2, 0.1, -0.3);
    let k = 8usize;
    let tri_counts: Vec<usize> = (0..2).map(|i| accel.meshes[accel.instances[i].mesh].triangle_count()).collect();
    let offsets = [0, tri_counts[0]];
    let n_cells = (tri_counts[0] + tri_counts[1]) * k * k;
    let mut observed = vec![0.0f64; n_cells];
    let n = 400_000;
    let mut rng = crate::rng::SequentialRng::new(12);
    for _ in 0..n {
        let s = lights.sample(&accel, &[], None, p, 0.0, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32())).unwrap();
        let sp = s.surface.unwrap();
        let (x, y) = (((sp.b1 * k as f32) as usize).min(k - 1), ((sp.b2 * k as f32) as usize).min(k - 1));
        observed[((offsets[s.light as usize] + sp.prim as usize) * k + y) * k + x] += 1.0;
    }
    let mut expected = vec![0.0f64; n_cells];
    for li in 0..2 {
        let mesh = &accel.meshes[accel.instances[li].mesh];
        let total: f64 = (0..mesh.triangle_count()).map(|t| mesh.triangle_area(t) as f64).sum();
        for t in 0..mesh.triangle_count() {
            let share = lights.selection_pmf(li as u32, 0.0) as f64 * mesh.triangle_area(t) as f64 / total;
            for y in 0..k {
                for x in 0..k {
                    let frac = if x + y < k - 1 { 2.0 } else if x + y == k - 1 { 1.0 } else { 0.0 };
                    expected[((offsets[li] + t) * k + y) * k + x] = n as f64 * share * frac / (k * k) as f64;
                }
            }
        }
    }
    let (stat, dof) = pearson(&observed, &expected);
    let p_value = crate::material::chi2::chi2_sf(stat, dof as f64);
    assert!(p_value > level(), "χ² = {stat:.1} with {dof} dof, p = {p_value:.2e}");
    // And the density each sample reports is the one pdf_area_hit gives for its point.
    for _ in 0..1000 {
        let s = lights.sample(&accel, &[], None, p, 0.0, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32())).unwrap();
        let again = lights.pdf_area_hit(&accel, p, &s.surface.unwrap(), 0.0);
        assert!((again - s.pdf).abs() <= 1e-3 * s.pdf, "pdf {} vs {}", s.pdf, again);
    }
}

fn test_map() -> Environment {
    let (w, h) = (64, 32);
    let mut texels = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let spot = if (x as i32 - 40).abs() < 3 && (y as i32 - 10).abs() < 2 { 200.0 } else { 0.0 };
            texels.push(Rgb::new(0.2 + x as f32 / w as f32 + spot, 0.1 + y as f32 / h as f32, 0.3));
        }
    }
    Environment::map(w, h, texels, 30.0)
}

#[test]
fn environment_map_directions_follow_their_pdf() {
    let env = test_map();
    let cfg = Chi2Config { samples: 400_000, theta_bins: 16, phi_bins: 32, ..Chi2Config::default() };
    let out = chi2_test(&cfg, |rng| env.sample(Vec3::ZERO, Vec2::new(rng.next_f32(), rng.next_f32())).map(|s| s.wi), |w| env.pdf(w) as f64);
    assert!(out.passes(level()), "{}", out.report(&cfg));
    assert!((out.integral - 1.0).abs() < 2e-3, "∫pdf = {}", out.integral);
}

#[test]
fn environment_map_estimates_its_own_integral() {
    // ∫ L(ω) dω by importance sampling equals the same integral by uniform sampling.
    let env = test_map();
    let mut rng = crate::rng::SequentialRng::new(4);
    let n = 200_000;
    let (mut a, mut b) = (0.0f64, 0.0f64);
    for _ in 0..n {
        // A sample may fail only where the density is zero (the poles); it then contributes 0.
        if let Some(s) = env.sample(Vec3::ZERO, Vec2::new(rng.next_f32(), rng.next_f32())) {
            a += (s.radiance.x / s.pdf) as f64;
        }
        let w = crate::sampling::uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        b += (env.radiance(w).x / crate::sampling::UNIFORM_SPHERE_PDF) as f64;
    }
    let (a, b) = (a / n as f64, b / n as f64);
    // Importance sampling of a map proportional to luminance has small variance: 1% is many σ.
    assert!((a - b).abs() < 0.03 * b, "importance {a} vs uniform {b}");
}

#[test]
fn constant_environment_is_uniform() {
    let env = Environment::Constant(Rgb::ONE);
    let cfg = Chi2Config { samples: 200_000, ..Chi2Config::default() };
    let out = chi2_test(&cfg, |rng| env.sample(Vec3::ZERO, Vec2::new(rng.next_f32(), rng.next_f32())).map(|s| s.wi), |w| env.pdf(w) as f64);
    assert!(out.passes(level()), "{}", out.report(&cfg));
}

#[test]
fn environment_rotation_turns_the_map_about_y() {
    let base = test_map();
    let Environment::Map(m) = &base else { unreachable!() };
    let turned = Environment::map(m.width, m.height, m.texels.clone(), 120.0);
    let unturned = Environment::map(m.width, m.height, m.texels.clone(), 0.0);
    let rot = Quat::from_rotation_y(120f32.to_radians());
    let mut rng = crate::rng::SequentialRng::new(2);
    for _ in 0..1000 {
        let w = crate::sampling::uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        let a = turned.radiance(rot * w);
        let b = unturned.radiance(w);
        // Same texel up to pixel-boundary rounding: compare on a smooth channel.
        assert!((a.y - b.y).abs() < 0.05, "{a:?} vs {b:?}");
    }
}

#[test]
fn spot_and_point_lights_follow_khr_lights_punctual() {
    let inner: f32 = 0.2;
    let outer: f32 = 0.6;
    let spot = PunctualLight {
        name: "spot".into(),
        intensity: Rgb::splat(5.0),
        motion: Motion::fixed(Affine3A::from_translation(Vec3::new(0.0, 3.0, 0.0)) * Affine3A::from_rotation_x(-std::f32::consts::FRAC_PI_2)),
        cone: Some((outer.cos(), inner.cos())),
        keys: None,
    };
    // Straight below: full intensity over distance squared.
    let s = spot.sample(Vec3::ZERO, 0.0).unwrap();
    assert!((s.radiance.x - 5.0 / 9.0).abs() < 1e-5, "{:?}", s.radiance);
    assert!((s.wi - Vec3::Y).length() < 1e-5);
    // At angle θ between the cones the extension's smooth falloff: ((cosθ − cos o)/(cos i − cos o))².
    for theta in [0.25f32, 0.4, 0.55] {
        let p = Vec3::new(3.0 * theta.tan(), 0.0, 0.0);
        let s = spot.sample(p, 0.0).unwrap();
        let t = ((theta.cos() - outer.cos()) / (inner.cos() - outer.cos())).clamp(0.0, 1.0);
        let expect = 5.0 * t * t / (p - Vec3::new(0.0, 3.0, 0.0)).length_squared();
        assert!((s.radiance.x - expect).abs() < 1e-4 * expect.max(1e-3), "θ {theta}: {} vs {expect}", s.radiance.x);
    }
    // Outside the outer cone: nothing.
    assert!(spot.sample(Vec3::new(3.0 * 0.7f32.tan(), 0.0, 0.0), 0.0).is_none());
    let point = PunctualLight { name: "p".into(), intensity: Rgb::splat(2.0), motion: Motion::fixed(Affine3A::from_translation(Vec3::X * 2.0)), cone: None, keys: None };
    let s = point.sample(Vec3::ZERO, 0.0).unwrap();
    assert!((s.radiance.x - 0.5).abs() < 1e-6 && s.delta);
}

/// Solid angle of a triangle seen from the origin (Van Oosterom & Strackee 1983).
fn triangle_solid_angle(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c)).abs();
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

#[test]
fn area_light_estimates_solid_angles_exactly() {
    // E[1[sample on light i] / pdf] is light i's solid angle: a closed form independent of the
    // sampling code, so a wrong area or selection pdf shows up here.
    let (accel, lights) = two_lights();
    let p = Vec3::new(0.2, 0.1, -0.3);
    let mut expected = [0.0f64; 2];
    for (i, e) in expected.iter_mut().enumerate() {
        let mesh = &accel.meshes[accel.instances[i].mesh];
        let o2w = accel.with_placement(i, 0.0, |p| p.object_to_world);
        for t in 0..mesh.triangle_count() {
            let [a, b, c] = mesh.vertices(t).map(|v| o2w.transform_point3(v) - p);
            *e += triangle_solid_angle(a, b, c);
        }
    }
    let n = 400_000;
    let mut sums = [0.0f64; 2];
    let mut sq = [0.0f64; 2];
    let mut rng = crate::rng::SequentialRng::new(8);
    for _ in 0..n {
        if let Some(s) = lights.sample(&accel, &[], None, p, 0.0, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32())) {
            let v = 1.0 / s.pdf as f64;
            sums[s.light as usize] += v;
            sq[s.light as usize] += v * v;
        }
    }
    for i in 0..2 {
        let m = sums[i] / n as f64;
        let se = ((sq[i] / n as f64 - m * m) / n as f64).sqrt();
        assert!((m - expected[i]).abs() < 4.0 * se && se < 0.01 * expected[i], "light {i}: {m} vs {} (se {se})", expected[i]);
    }
}

/// One light alone, for the emission tests.
fn only(accel: &Accel, light: Light) -> LightSampler {
    LightSampler::new(vec![light], vec![1.0], accel.instances.len())
}

fn spot_light() -> PunctualLight {
    let (inner, outer) = (0.3f32, 0.7f32);
    let turned = Affine3A::from_rotation_translation(Quat::from_rotation_x(-1.2) * Quat::from_rotation_z(0.4), Vec3::new(0.3, 1.0, -0.2));
    PunctualLight { name: "spot".into(), intensity: Rgb::new(4.0, 2.0, 1.0), motion: Motion::fixed(turned), cone: Some((outer.cos(), inner.cos())), keys: None }
}

#[test]
fn emission_directions_follow_their_pdf() {
    // Light paths leave area lights cosine-weighted about the front (either face of a two-sided
    // light), point lights uniformly and spot lights uniformly inside their outer cone.
    let (accel, both) = two_lights();
    let cfg = Chi2Config { samples: 300_000, theta_bins: 12, phi_bins: 24, ..Chi2Config::default() };
    let emit = |lights: &LightSampler, rng: &mut crate::rng::SequentialRng| {
        let (a, b, c, d, e) = (rng.next_f32(), rng.next_f32(), rng.next_f32(), rng.next_f32(), rng.next_f32());
        lights.sample_emission(&accel, &[], None, 0.0, a, Vec2::new(b, c), Vec2::new(d, e)).map(|em| em.dir)
    };
    let normal = |i: usize| accel.pose_geometric(i as u32, 0, 0.3, 0.3, 0.0).ng;
    for (i, two_sided) in [(0usize, false), (1, true)] {
        let lights = only(&accel, both.lights[i].clone());
        let n = normal(i);
        let pdf = |w: Vec3| {
            let c = w.dot(n) as f64;
            if two_sided { c.abs() / (2.0 * std::f64::consts::PI) } else { c.max(0.0) / std::f64::consts::PI }
        };
        let out = chi2_test(&cfg, |rng| emit(&lights, rng), pdf);
        assert!(out.passes(level()), "area light {i}: {}", out.report(&cfg));
    }
    let spot = spot_light();
    let axis = spot.motion.at(0.0).transform_vector3(-Vec3::Z).normalize();
    let cos_outer = spot.cone.unwrap().0 as f64;
    let lights = only(&accel, Light::Punctual(spot));
    let cone = |w: Vec3| if (w.dot(axis) as f64) >= cos_outer { 1.0 / (2.0 * std::f64::consts::PI * (1.0 - cos_outer)) } else { 0.0 };
    let out = chi2_test(&cfg, |rng| emit(&lights, rng), cone);
    assert!(out.passes(level()), "spot light: {}", out.report(&cfg));
    let point = PunctualLight { name: "bulb".into(), intensity: Rgb::ONE, motion: Motion::fixed(Affine3A::IDENTITY), cone: None, keys: None };
    let lights = only(&accel, Light::Punctual(point));
    let out = chi2_test(&cfg, |rng| emit(&lights, rng), |_| 1.0 / (4.0 * std::f64::consts::PI));
    assert!(out.passes(level()), "point light: {}", out.report(&cfg));
}

#[test]
fn emission_weights_average_to_the_emitted_power() {
    // A light path's starting weight is Le·|cos| / (pdf of point · pdf of direction), selection
    // included, so its mean is the total power Φ of all lights: π·L·A per emitting face of an area
    // light, 4π·I for a point light, 2π·I·∫ falloff(cos θ) d cos θ for a spot light, and E·πR²
    // and 4π·L·πR² for directional light and a constant environment entering through the disk
    // of the scene's radius R.
    let (accel, areas) = two_lights();
    let area = |i: usize| -> f64 {
        let Light::Area(a) = &areas.lights[i] else { unreachable!() };
        let faces = if a.two_sided { 2.0 } else { 1.0 };
        std::f64::consts::PI * faces * a.radiance.x as f64 * a.world_area(&accel, 0.0) as f64
    };
    let spot = spot_light();
    let (cos_outer, _) = spot.cone.unwrap();
    let steps = 20_000;
    let falloff: f64 = (0..steps).map(|k| spot.falloff(cos_outer + (1.0 - cos_outer) * (k as f32 + 0.5) / steps as f32, 0.0) as f64).sum::<f64>() * (1.0 - cos_outer as f64) / steps as f64;
    let bounds = accel.world_bounds();
    let r = 0.5 * bounds.extent().length() as f64;
    let disk = std::f64::consts::PI * r * r;
    let sun = DirectionalLight { name: "sun".into(), irradiance: Rgb::splat(0.8), motion: Motion::fixed(Affine3A::from_rotation_x(-0.9)), keys: None };
    let sky = 0.25f32;
    let expected = [
        area(0),
        area(1),
        4.0 * std::f64::consts::PI * 1.5,
        2.0 * std::f64::consts::PI * spot.intensity.x as f64 * falloff,
        0.8 * disk,
        4.0 * std::f64::consts::PI * sky as f64 * disk,
    ];
    let lights = vec![
        areas.lights[0].clone(),
        areas.lights[1].clone(),
        Light::Punctual(PunctualLight { name: "bulb".into(), intensity: Rgb::splat(1.5), motion: Motion::fixed(Affine3A::IDENTITY), cone: None, keys: None }),
        Light::Punctual(spot),
        Light::Directional(sun),
        Light::Environment,
    ];
    let env = Environment::Constant(Rgb::splat(sky));
    let lights = LightSampler::new(lights, vec![1.0, 0.7, 0.5, 0.8, 0.3, 0.6], accel.instances.len());
    let n = 400_000;
    let mut rng = crate::rng::SequentialRng::new(5);
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let (a, b, c, d, e) = (rng.next_f32(), rng.next_f32(), rng.next_f32(), rng.next_f32(), rng.next_f32());
        let w = lights.sample_emission(&accel, &[], Some(&env), 0.0, a, Vec2::new(b, c), Vec2::new(d, e)).map_or(0.0, |em| em.weight.x as f64);
        sum += w;
        sum2 += w * w;
    }
    let mean = sum / n as f64;
    let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
    let power: f64 = expected.iter().sum();
    assert!((mean - power).abs() < 4.0 * se, "mean weight {mean} ± {se}, power {power} ({expected:?})");
    assert!(se < 0.01 * power, "{se} against {power}: too noisy to tell a wrong factor");
}
