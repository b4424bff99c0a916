//! Cross-model BSDF tests: χ² goodness of fit of every sampler against its pdf, sample/pdf/eval
//! consistency, white-furnace energy checks, delta-lobe bookkeeping, Snell's law and the η²
//! scaling, the adjoint relation, and the glTF mapping in `bsdf_at`.

use super::bsdf::{reflect, Bsdf, Component, TransportMode};
use super::chi2::{chi2_test, integrate_sphere, sidak_level, Chi2Config};
use super::microfacet::Microfacet;
use super::*;
use crate::math::{Rgb, Vec2, Vec3, Vec4};
use crate::rng::SequentialRng;
use crate::sampling::uniform_sphere;
use std::f64::consts::PI;

/// Šidák family size: an upper bound on the number of χ² tests in this module (conservative).
const CHI2_FAMILY: usize = 160;
const ALPHA: f64 = 0.01;

const R: TransportMode = TransportMode::Radiance;
const I: TransportMode = TransportMode::Importance;

fn sph(theta_deg: f32, phi: f32) -> Vec3 {
    let t = theta_deg.to_radians();
    Vec3::new(t.sin() * phi.cos(), t.sin() * phi.sin(), t.cos())
}

fn mr(base: Rgb, metallic: f32, roughness: f32, specular: f32) -> SurfaceBsdf {
    SurfaceBsdf::MetallicRoughness(mr_of(base, metallic, roughness, specular))
}

fn mr_of(base: Rgb, metallic: f32, roughness: f32, specular: f32) -> MetallicRoughness {
    MetallicRoughness::new(base, metallic, roughness, specular, Rgb::ONE, 1.5)
}

fn coated(base: MetallicRoughness, weight: f32, coat_roughness: f32) -> SurfaceBsdf {
    SurfaceBsdf::Coated(Coated::new(base, weight, coat_roughness))
}

fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-7
}

/// Checks one sample against pdf/eval (smooth) or propagate_specular (delta).
fn check_sample(b: &SurfaceBsdf, wo: Vec3, mode: TransportMode, s: &BsdfSample) -> Result<(), String> {
    if !(s.pdf > 0.0) || !s.weight.is_finite() || s.weight.min_element() < 0.0 || !s.wi.is_finite() {
        return Err(format!("bad sample {s:?}"));
    }
    if (s.wi.length() - 1.0).abs() > 1e-4 {
        return Err(format!("wi not unit: {s:?}"));
    }
    if s.is_delta() {
        let Some((wi, f)) = b.propagate_specular(s.component, wo, mode) else {
            return Err(format!("propagate_specular({:?}) is None for a sampled delta lobe", s.component));
        };
        if (wi - s.wi).length() > 1e-5 {
            return Err(format!("propagate direction {wi} vs sampled {}", s.wi));
        }
        let g = s.weight * s.pdf;
        if !(close(g.x, f.x, 1e-5) && close(g.y, f.y, 1e-5) && close(g.z, f.z, 1e-5)) {
            return Err(format!("delta weight·pdf {g} vs F {f}"));
        }
        if s.pdf > 1.0 + 1e-6 {
            return Err(format!("delta lobe probability {} > 1", s.pdf));
        }
        return Ok(());
    }
    let p = b.pdf(wo, s.wi, mode);
    if !close(p, s.pdf, 1e-4) {
        return Err(format!("sample pdf {} vs pdf() {p} at wi {}", s.pdf, s.wi));
    }
    let f = b.eval(wo, s.wi, mode);
    let w = f * (s.wi.z.abs() / s.pdf);
    if !(close(w.x, s.weight.x, 1e-4) && close(w.y, s.weight.y, 1e-4) && close(w.z, s.weight.z, 1e-4)) {
        return Err(format!("sample weight {} vs eval·|cos|/pdf {w} at wi {}", s.weight, s.wi));
    }
    if s.component.is_transmission() != (s.wi.z * wo.z < 0.0) {
        return Err(format!("component {:?} but wo.z {} wi.z {}", s.component, wo.z, s.wi.z));
    }
    Ok(())
}

struct Case {
    name: String,
    bsdf: SurfaceBsdf,
    wo: Vec3,
    mode: TransportMode,
}

fn case(name: impl Into<String>, bsdf: SurfaceBsdf, wo: Vec3, mode: TransportMode) -> Case {
    Case { name: name.into(), bsdf, wo, mode }
}

/// Runs χ² on every case (fixed seeds) and the per-sample consistency checks; fails listing all
/// failing cases.
fn run_chi2(cases: &[Case], samples: usize) {
    let level = sidak_level(ALPHA, CHI2_FAMILY);
    let mut failures = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let cfg = Chi2Config { samples, seed: 1000 + k as u64, ..Default::default() };
        let mut errors: Vec<String> = Vec::new();
        let b = c.bsdf;
        let out = chi2_test(
            &cfg,
            |r: &mut SequentialRng| {
                let (ul, u) = (r.next_f32(), Vec2::new(r.next_f32(), r.next_f32()));
                let s = b.sample(c.wo, ul, u, c.mode)?;
                if let Err(e) = check_sample(&b, c.wo, c.mode, &s) {
                    if errors.len() < 3 {
                        errors.push(e);
                    }
                }
                if s.is_delta() {
                    None
                } else {
                    Some(s.wi)
                }
            },
            |w| b.pdf(c.wo, w, c.mode) as f64,
        );
        if !out.passes(level) {
            failures.push(format!("{}: {}", c.name, out.report(&cfg)));
        }
        if !errors.is_empty() {
            failures.push(format!("{}: {}", c.name, errors.join("; ")));
        }
        if out.integral > 1.0 + 1e-4 {
            failures.push(format!("{}: ∫pdf = {} > 1", c.name, out.integral));
        }
    }
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
}

const ANGLES: [f32; 3] = [0.0, 45.0, 85.0];

#[test]
fn chi2_lambert() {
    let b = SurfaceBsdf::Lambert(Lambert { albedo: Rgb::new(0.8, 0.5, 0.2) });
    let cases: Vec<Case> = ANGLES.iter().map(|&t| case(format!("lambert θo {t}"), b, sph(t, 0.3), R)).collect();
    run_chi2(&cases, 1_000_000);
}

fn mr_cases(roughness: f32) -> Vec<Case> {
    let base = Rgb::new(0.9, 0.6, 0.3);
    let mut cases = Vec::new();
    for &m in &[0.0, 0.5, 1.0] {
        for &t in &ANGLES {
            cases.push(case(format!("MR r {roughness} m {m} s 1 θo {t}"), mr(base, m, roughness, 1.0), sph(t, 0.3), R));
        }
    }
    for &s in &[0.0, 0.5] {
        for &t in &ANGLES {
            cases.push(case(format!("MR r {roughness} m 0 s {s} θo {t}"), mr(base, 0.0, roughness, s), sph(t, 0.3), R));
        }
    }
    let tinted = SurfaceBsdf::MetallicRoughness(MetallicRoughness::new(Rgb::new(0.2, 0.3, 0.9), 0.0, roughness, 0.7, Rgb::new(1.0, 0.2, 8.0), 1.9));
    cases.push(case(format!("MR r {roughness} specularColor θo 60"), tinted, sph(60.0, 2.0), I));
    cases
}

#[test]
fn chi2_metallic_roughness_r02() {
    run_chi2(&mr_cases(0.2), 1_000_000);
}
#[test]
fn chi2_metallic_roughness_r05() {
    run_chi2(&mr_cases(0.5), 1_000_000);
}
#[test]
fn chi2_metallic_roughness_r10() {
    run_chi2(&mr_cases(1.0), 1_000_000);
}

/// Roughness 0: the diffuse density must match and the delta lobe must take exactly the
/// probability mass 1 − ∫pdf (the null cell).
#[test]
fn chi2_metallic_roughness_smooth() {
    let mut cases = Vec::new();
    for &m in &[0.0, 0.5] {
        for &t in &[0.0, 60.0, 85.0] {
            cases.push(case(format!("MR smooth m {m} θo {t}"), mr(Rgb::new(0.7, 0.7, 0.2), m, 0.0, 1.0), sph(t, 1.0), R));
        }
    }
    run_chi2(&cases, 1_000_000);
}

/// Clear coats: rough over rough, rough over a smooth metal (the base's mirror lobe is the null
/// cell), smooth over a rough base, and a half-weight coat over pure Lambert.
#[test]
fn chi2_clearcoat() {
    let base = Rgb::new(0.8, 0.4, 0.2);
    let mut cases = Vec::new();
    for &t in &ANGLES {
        cases.push(case(format!("coat r .3 over MR r .6 m .3 θo {t}"), coated(mr_of(base, 0.3, 0.6, 1.0), 1.0, 0.3), sph(t, 0.3), R));
        cases.push(case(format!("coat r .5 over smooth metal θo {t}"), coated(mr_of(base, 1.0, 0.0, 1.0), 1.0, 0.5), sph(t, 0.3), R));
        cases.push(case(format!("smooth coat over MR r .6 θo {t}"), coated(mr_of(base, 0.0, 0.6, 1.0), 1.0, 0.0), sph(t, 0.3), I));
        cases.push(case(format!("coat .5 r .2 over Lambert θo {t}"), coated(mr_of(base, 0.0, 0.7, 0.0), 0.5, 0.2), sph(t, 0.3), R));
    }
    run_chi2(&cases, 1_000_000);
}

/// Over a black base the coat is all there is: its directional albedo is clearcoat ·
/// Schlick(0.04, cos θo) times the GGX albedo with F = 1 (the independent integral), or times 1
/// for the smooth coat, where sampling must find exactly that mirror coefficient.
#[test]
fn clearcoat_over_black_reflects_its_fresnel_share() {
    let black = mr_of(Rgb::ZERO, 0.0, 0.5, 0.0);
    let mut failures = Vec::new();
    for (k, &t) in [0.0f32, 45.0, 75.0].iter().enumerate() {
        let wo = sph(t, 0.0);
        let share = 0.7 * fresnel::schlick_f(0.04, 1.0, wo.z) as f64;
        let smooth = coated(black, 0.7, 0.0);
        let s = smooth.sample(wo, 0.5, Vec2::new(0.3, 0.6), R).expect("the smooth coat reflects");
        let k_mirror = (s.weight * s.pdf).x as f64;
        if !(s.component == Component::SpecularReflection && (k_mirror - share).abs() < 1e-6 && (s.wi - reflect(wo)).length() < 1e-6) {
            failures.push(format!("smooth coat θo {t}: {s:?}, want mirror coefficient {share}"));
        }
        for &r in &[0.3f32, 0.8] {
            let b = coated(black, 0.7, r);
            let want = share * ggx_f1_albedo_reference((r * r) as f64, wo);
            let (mc, se) = mc_albedo(&b, wo, R, 200_000, 71 + k as u64);
            let q = quad_albedo(&b, wo, R)[0];
            if (mc[0] - want).abs() > 4.0 * se[0] + 1e-6 || (q - want).abs() > 1e-4 {
                failures.push(format!("coat r {r} θo {t}: sampled {:.6} ± {:.6}, quadrature {q:.6}, want {want:.6}", mc[0], se[0]));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Over a white perfect mirror the coat's mirror lobe and the base's are one component: a smooth
/// coat leaves a mirror of coefficient exactly (1 − b) + b = 1 (b = clearcoat · F(cos θo)); a
/// rough one leaves the base's mirror lobe 1 − b and adds b times its GGX albedo.
#[test]
fn clearcoat_over_a_mirror_shares_its_mirror_lobe() {
    let mirror = mr_of(Rgb::ONE, 1.0, 0.0, 1.0);
    for (k, &t) in [0.0f32, 60.0, 80.0].iter().enumerate() {
        let wo = sph(t, 0.2);
        let b = 0.8 * fresnel::schlick_f(0.04, 1.0, wo.z);
        let smooth = coated(mirror, 0.8, 0.0);
        let (wi, f) = smooth.propagate_specular(Component::SpecularReflection, wo, R).unwrap();
        assert!((wi - reflect(wo)).length() < 1e-6 && (f - Rgb::ONE).abs().max_element() < 1e-6, "θo {t}: {f}");
        let s = smooth.sample(wo, 0.99, Vec2::new(0.5, 0.5), R).unwrap();
        assert!((s.pdf - 1.0).abs() < 1e-6 && (s.weight - Rgb::ONE).abs().max_element() < 1e-6, "θo {t}: {s:?}");
        let rough = coated(mirror, 0.8, 0.5);
        let (_, f) = rough.propagate_specular(Component::SpecularReflection, wo, R).unwrap();
        assert!((f - Rgb::splat(1.0 - b)).abs().max_element() < 1e-6, "θo {t}: base mirror {f}, want {}", 1.0 - b);
        let want = (1.0 - b) as f64 + b as f64 * ggx_f1_albedo_reference(0.25, wo);
        let (mc, se) = mc_albedo(&rough, wo, R, 200_000, 91 + k as u64);
        assert!((mc[0] - want).abs() < 4.0 * se[0] + 1e-6, "θo {t}: albedo {} ± {}, want {want}", mc[0], se[0]);
    }
}

/// The base is seen through (1 − clearcoat · F(cos θo)) of the mix; a coat of weight 0 leaves it
/// exactly.
#[test]
fn clearcoat_scales_the_base_by_what_the_coat_does_not_reflect() {
    let base = mr_of(Rgb::new(0.6, 0.5, 0.4), 0.2, 0.7, 1.0);
    let mut rng = SequentialRng::new(5);
    for _ in 0..200 {
        let wo = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32())).with_z(rng.next_f32().max(0.01));
        let wi = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32())).with_z(rng.next_f32().max(0.01));
        let (wo, wi) = (wo.normalize(), wi.normalize());
        let none = coated(base, 0.0, 0.4);
        assert_eq!(none.eval(wo, wi, R), base.eval(wo, wi, R));
        assert_eq!(none.pdf(wo, wi, R), base.pdf(wo, wi, R));
        // A smooth coat adds nothing off the mirror direction.
        let c = 0.9;
        let f = coated(base, c, 0.0).eval(wo, wi, R);
        let want = base.eval(wo, wi, R) * (1.0 - c * fresnel::schlick_f(0.04, 1.0, wo.z));
        assert!((f - want).abs().max_element() <= 1e-6 * want.max_element().max(1.0), "{f} vs {want}");
    }
}

#[test]
fn chi2_rough_dielectric() {
    let tint = Rgb::new(1.0, 0.8, 0.6);
    let mut cases = Vec::new();
    for &r in &[0.2f32, 0.5, 1.0] {
        let d = SurfaceBsdf::Dielectric(Dielectric::rough(1.5, r * r, tint));
        for &t in &[0.0, 45.0, 80.0] {
            cases.push(case(format!("rough dielectric r {r} outside θo {t}"), d, sph(t, 0.5), R));
        }
        // Inside: 70° is beyond the critical angle (41.8°).
        for &t in &[0.0, 30.0, 70.0] {
            cases.push(case(format!("rough dielectric r {r} inside θo {t}"), d, -sph(t, 0.5), if t == 30.0 { I } else { R }));
        }
    }
    let water = SurfaceBsdf::Dielectric(Dielectric::rough(1.33, 0.09, Rgb::ONE));
    cases.push(case("rough water r 0.3 outside θo 60", water, sph(60.0, 4.0), I));
    run_chi2(&cases, 1_000_000);
}

#[test]
fn chi2_thin_walls_and_mixtures() {
    let tint = Rgb::new(0.9, 0.7, 0.5);
    let mut cases = Vec::new();
    for &r in &[0.3f32, 0.7] {
        let d = SurfaceBsdf::ThinDielectric(ThinDielectric::rough(1.5, r * r, tint));
        for &t in &[30.0, 80.0] {
            cases.push(case(format!("rough thin r {r} θo {t}"), d, sph(t, 0.2), R));
            cases.push(case(format!("rough thin r {r} back θo {t}"), d, -sph(t, 0.2), R));
        }
    }
    let base = Rgb::new(0.8, 0.5, 0.3);
    let thin_mix = |r: f32, m: f32, t: f32| {
        let alpha = if r > 0.0 { r * r } else { 0.0 };
        let iface = Interface::Thin(if r > 0.0 { ThinDielectric::rough(1.5, alpha, base) } else { ThinDielectric::smooth(1.5, base) });
        SurfaceBsdf::Mixture(Mixture::new(MetallicRoughness::new(base, m, r, 1.0, Rgb::ONE, 1.5), iface, t))
    };
    let solid_mix = |r: f32, m: f32, t: f32| {
        let iface = Interface::Solid(if r > 0.0 { Dielectric::rough(1.5, r * r, base) } else { Dielectric::smooth(1.5, base) });
        SurfaceBsdf::Mixture(Mixture::new(MetallicRoughness::new(base, m, r, 1.0, Rgb::ONE, 1.5), iface, t))
    };
    for &t in &[30.0, 80.0] {
        cases.push(case(format!("thin mix r .5 m .3 t .5 θo {t}"), thin_mix(0.5, 0.3, 0.5), sph(t, 0.2), R));
        cases.push(case(format!("thin mix r .5 m .3 t .5 back θo {t}"), thin_mix(0.5, 0.3, 0.5), -sph(t, 0.2), R));
        cases.push(case(format!("solid mix r .5 m .2 t .6 outside θo {t}"), solid_mix(0.5, 0.2, 0.6), sph(t, 0.2), R));
        cases.push(case(format!("smooth thin mix m 0 t .5 θo {t}"), thin_mix(0.0, 0.0, 0.5), sph(t, 0.2), R));
        cases.push(case(format!("smooth solid mix m .4 t .5 θo {t}"), solid_mix(0.0, 0.4, 0.5), sph(t, 0.2), I));
    }
    cases.push(case("solid mix r .5 m .2 t .6 inside θo 20", solid_mix(0.5, 0.2, 0.6), -sph(20.0, 0.2), R));
    run_chi2(&cases, 1_000_000);
}

/// Mean and standard error (per channel) of the sample weights: the albedo estimate by sampling
/// (delta lobes included).
fn mc_albedo(b: &SurfaceBsdf, wo: Vec3, mode: TransportMode, n: usize, seed: u64) -> ([f64; 3], [f64; 3]) {
    let mut rng = SequentialRng::new(seed);
    let (mut s, mut s2) = ([0.0f64; 3], [0.0f64; 3]);
    for _ in 0..n {
        let (ul, u) = (rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()));
        if let Some(x) = b.sample(wo, ul, u, mode) {
            for c in 0..3 {
                let v = x.weight[c] as f64;
                s[c] += v;
                s2[c] += v * v;
            }
        }
    }
    let nf = n as f64;
    let mut mean = [0.0; 3];
    let mut se = [0.0; 3];
    for c in 0..3 {
        mean[c] = s[c] / nf;
        se[c] = ((s2[c] / nf - mean[c] * mean[c]).max(0.0) / nf).sqrt();
    }
    (mean, se)
}

/// The albedo by deterministic quadrature of eval·|cos θi| over the sphere, plus the delta
/// lobes' coefficients from propagate_specular.
fn quad_albedo(b: &SurfaceBsdf, wo: Vec3, mode: TransportMode) -> [f64; 3] {
    quad_albedo_channels(b, wo, mode, 3)
}

/// `channels` = 1 for grey materials: the first channel is integrated and copied.
fn quad_albedo_channels(b: &SurfaceBsdf, wo: Vec3, mode: TransportMode, channels: usize) -> [f64; 3] {
    let cfg = Chi2Config { tolerance: 1e-7, ..Default::default() };
    let mut out = [0.0; 3];
    for c in 0..channels {
        out[c] = integrate_sphere(&|wi: Vec3| (b.eval(wo, wi, mode)[c] * wi.z.abs()) as f64, &cfg);
    }
    for c in channels..3 {
        out[c] = out[0];
    }
    for comp in [Component::SpecularReflection, Component::SpecularTransmission] {
        if let Some((_, f)) = b.propagate_specular(comp, wo, mode) {
            for c in 0..3 {
                out[c] += f[c] as f64;
            }
        }
    }
    out
}

/// White furnace: for many materials and angles the sampling estimate of the albedo equals the
/// quadrature of eval (and the delta coefficients) within 4 standard errors, and never exceeds
/// 1 + 3σ — except the rough glTF dielectric layer, whose spec formula (diffuse weighted by
/// 1 − s·max F(VdotH) per wi) is not energy conserving towards grazing incidence (albedo ≈ 1.5 at
/// θo = 89°, roughness 0.2): there the excess is asserted to be the spec's, i.e. to vanish at
/// normal incidence and to stay below 1 + s.
#[test]
fn furnace_sampling_matches_quadrature_and_conserves_energy() {
    let white = Rgb::ONE;
    let col = Rgb::new(0.9, 0.5, 0.2);
    let mut mats: Vec<(String, SurfaceBsdf)> = Vec::new();
    for &r in &[0.0f32, 0.2, 0.5, 1.0] {
        for &m in &[0.0f32, 0.5, 1.0] {
            mats.push((format!("MR white r {r} m {m}"), mr(white, m, r, 1.0)));
        }
        mats.push((format!("MR col r {r} m 0.3 s 0.6"), mr(col, 0.3, r, 0.6)));
        mats.push((format!("MR white ior 3 r {r}"), SurfaceBsdf::MetallicRoughness(MetallicRoughness::new(white, 0.0, r, 1.0, Rgb::ONE, 3.0))));
        if r > 0.0 {
            mats.push((format!("rough dielectric r {r}"), SurfaceBsdf::Dielectric(Dielectric::rough(1.5, r * r, white))));
            mats.push((format!("rough thin r {r}"), SurfaceBsdf::ThinDielectric(ThinDielectric::rough(1.5, r * r, white))));
        } else {
            mats.push(("smooth dielectric".into(), SurfaceBsdf::Dielectric(Dielectric::smooth(1.5, white))));
            mats.push(("smooth thin".into(), SurfaceBsdf::ThinDielectric(ThinDielectric::smooth(1.5, white))));
        }
        let iface = Interface::Thin(if r > 0.0 { ThinDielectric::rough(1.5, r * r, white) } else { ThinDielectric::smooth(1.5, white) });
        mats.push((format!("thin mix r {r} m .3 t .5"), SurfaceBsdf::Mixture(Mixture::new(MetallicRoughness::new(white, 0.3, r, 1.0, Rgb::ONE, 1.5), iface, 0.5))));
    }
    mats.push(("lambert".into(), SurfaceBsdf::Lambert(Lambert { albedo: white })));
    for &(r, m, dt) in &[(1.0f32, 0.0f32, 0.5f32), (0.4, 0.3, 0.8), (0.0, 0.0, 0.3)] {
        mats.push((format!("translucent white r {r} m {m} dt {dt}"), translucent(mr_of(white, m, r, 1.0), dt, white)));
    }
    for &(r, m, t) in &[(0.4f32, 0.0f32, 300.0f32), (0.0, 0.5, 500.0), (0.8, 1.0, 250.0)] {
        // "col": the film colours a white base, so every channel is integrated.
        mats.push((format!("iridescent col white r {r} m {m} film {t} nm"), SurfaceBsdf::Iridescent(Iridescent::new(mr_of(white, m, r, 1.0), 1.0, 1.3, t))));
    }
    mats.push(("translucent col r .5 dt .6".into(), translucent(mr_of(col, 0.0, 0.5, 0.7), 0.6, Rgb::new(0.3, 0.8, 0.6))));
    for &(r, cr) in &[(0.5f32, 0.0f32), (0.5, 0.3), (0.0, 0.3), (0.0, 0.0), (1.0, 1.0)] {
        mats.push((format!("coated white r {r} m .5 coat r {cr}"), coated(mr_of(white, 0.5, r, 1.0), 1.0, cr)));
    }
    // Whether the material contains the rough glTF dielectric layer (metallic < 1, specular > 0).
    let gltf_layer = |b: &SurfaceBsdf| {
        let m = match b {
            SurfaceBsdf::MetallicRoughness(m) => *m,
            SurfaceBsdf::Mixture(x) if x.weight < 1.0 => x.opaque,
            SurfaceBsdf::Coated(c) => c.base,
            SurfaceBsdf::Translucent(t) => t.base,
            SurfaceBsdf::Iridescent(i) => i.base,
            _ => return None,
        };
        (!m.is_delta() && m.metallic < 1.0 && m.specular > 0.0).then_some(m.specular as f64)
    };
    let mut failures = Vec::new();
    let mut worst_excess = 0.0f64;
    let mut k = 0;
    for (name, b) in &mats {
        for &t in &[0.0f32, 50.0, 80.0, 89.0] {
            for &side in &[1.0f32, -1.0] {
                let two_sided = matches!(b, SurfaceBsdf::Dielectric(_) | SurfaceBsdf::ThinDielectric(_) | SurfaceBsdf::Mixture(_) | SurfaceBsdf::Translucent(_));
                if side < 0.0 && !two_sided {
                    continue;
                }
                let wo = sph(t, 0.4) * side;
                k += 1;
                let (mc, se) = mc_albedo(b, wo, I, 200_000, 77 + k);
                let grey = !name.contains("col");
                let q = quad_albedo_channels(b, wo, I, if grey { 1 } else { 3 });
                for c in 0..3 {
                    let tol = 4.0 * se[c] + 2e-4;
                    if (mc[c] - q[c]).abs() > tol {
                        failures.push(format!("{name} θo {t} side {side} ch {c}: sampled {:.5} ± {:.5} vs quadrature {:.5}", mc[c], se[c], q[c]));
                    }
                    let exceeds = mc[c] > 1.0 + 3.0 * se[c] + 1e-5 || q[c] > 1.0 + 2e-4;
                    if let (Some(s), true) = (gltf_layer(b), t > 0.0) {
                        worst_excess = worst_excess.max(q[c] - 1.0);
                        if q[c] > 1.0 + s {
                            failures.push(format!("{name} θo {t}: albedo {:.5} above 1 + s", q[c]));
                        }
                    } else if exceeds {
                        failures.push(format!("{name} θo {t} side {side} ch {c}: albedo {:.5} ± {:.5} (quadrature {:.5}) exceeds 1", mc[c], se[c], q[c]));
                    }
                }
            }
        }
    }
    eprintln!("worst excess of the glTF dielectric layer over 1: {worst_excess:.4}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The same comparison against a plain uniform-sphere Monte Carlo integration of eval, for rough
/// materials where its variance is moderate.
#[test]
fn furnace_sampling_matches_uniform_sphere_estimate() {
    let mats = [
        ("MR r .5 m .5", mr(Rgb::new(0.9, 0.5, 0.2), 0.5, 0.5, 1.0)),
        ("MR r 1 m 0", mr(Rgb::ONE, 0.0, 1.0, 1.0)),
        ("rough dielectric r .7", SurfaceBsdf::Dielectric(Dielectric::rough(1.5, 0.49, Rgb::ONE))),
        ("rough thin r .7", SurfaceBsdf::ThinDielectric(ThinDielectric::rough(1.5, 0.49, Rgb::ONE))),
    ];
    let mut failures = Vec::new();
    for (k, (name, b)) in mats.iter().enumerate() {
        let wo = sph(40.0, 0.1);
        let (mc, se) = mc_albedo(b, wo, I, 200_000, 5 + k as u64);
        let mut rng = SequentialRng::new(900 + k as u64);
        let n = 2_000_000;
        let (mut s, mut s2) = ([0.0f64; 3], [0.0f64; 3]);
        for _ in 0..n {
            let wi = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            let f = b.eval(wo, wi, I) * (wi.z.abs() * 4.0 * std::f32::consts::PI);
            for c in 0..3 {
                s[c] += f[c] as f64;
                s2[c] += (f[c] as f64).powi(2);
            }
        }
        for c in 0..3 {
            let m = s[c] / n as f64;
            let su = ((s2[c] / n as f64 - m * m) / n as f64).sqrt();
            let sigma = (se[c] * se[c] + su * su).sqrt();
            if (m - mc[c]).abs() > 4.0 * sigma {
                failures.push(format!("{name} ch {c}: sampled {:.5} ± {:.5}, uniform {:.5} ± {:.5}", mc[c], se[c], m, su));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn lambert_albedo_is_base_color_exactly() {
    let albedo = Rgb::new(0.8, 0.5, 0.2);
    let b = SurfaceBsdf::Lambert(Lambert { albedo });
    let mut rng = SequentialRng::new(4);
    for _ in 0..10_000 {
        let wo = sph(rng.next_f32() * 89.0, rng.next_f32() * 6.0);
        let s = b.sample(wo, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()), R).unwrap();
        assert_eq!(s.weight, albedo);
    }
    let q = quad_albedo(&b, sph(30.0, 0.0), R);
    for c in 0..3 {
        assert!((q[c] - albedo[c] as f64).abs() < 1e-6, "{q:?}");
    }
    // specularFactor 0, metallic 0 maps to exactly Lambert.
    let desc = MaterialDesc { base_color: albedo, metallic: 0.0, roughness: 0.5, specular: 0.0, ..Default::default() };
    assert!(matches!(bsdf_at(&desc, &[], Vec2::ZERO), SurfaceBsdf::Lambert(l) if l.albedo == albedo));
    // And the MetallicRoughness model with s = 0 is Lambert too.
    let m = mr(albedo, 0.0, 0.5, 0.0);
    let wo = sph(30.0, 0.0);
    let wi = sph(60.0, 2.0);
    assert!((m.eval(wo, wi, R) - albedo / std::f32::consts::PI).abs().max_element() < 1e-7);
}

/// Delta-only materials conserve energy exactly: every sample's weight is 1 for white.
#[test]
fn mirror_and_smooth_dielectrics_conserve_energy_exactly() {
    let mirror_desc = MaterialDesc { metallic: 1.0, roughness: 0.0, base_color: Rgb::ONE, ..Default::default() };
    let mirror = bsdf_at(&mirror_desc, &[], Vec2::ZERO);
    assert_eq!(mapping_description(&mirror_desc).0, "perfect mirror");
    assert!(!mirror.has_smooth());
    let white_dielectric_mr = mr(Rgb::ONE, 0.0, 0.0, 1.0);
    let glass = SurfaceBsdf::Dielectric(Dielectric::smooth(1.5, Rgb::ONE));
    let thin = SurfaceBsdf::ThinDielectric(ThinDielectric::smooth(1.5, Rgb::ONE));
    let mut rng = SequentialRng::new(8);
    for _ in 0..20_000 {
        let t = rng.next_f32() * 89.9;
        let wo = sph(t, rng.next_f32() * 6.0);
        let (ul, u) = (rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()));
        let s = mirror.sample(wo, ul, u, R).unwrap();
        assert_eq!(s.component, Component::SpecularReflection);
        assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-6 && s.pdf == 1.0, "{s:?}");
        assert!((s.wi - reflect(wo)).length() < 1e-7);
        // White smooth glTF dielectric: (1 − F)·Lambert + F·mirror, every weight 1.
        let s = white_dielectric_mr.sample(wo, ul, u, R).unwrap();
        assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-5, "{s:?}");
        for (b, wo) in [(glass, wo), (glass, -wo), (thin, wo), (thin, -wo)] {
            let s = b.sample(wo, ul, u, I).unwrap();
            assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-6, "{s:?}");
            let r = b.propagate_specular(Component::SpecularReflection, wo, I).unwrap().1;
            let tr = b.propagate_specular(Component::SpecularTransmission, wo, I).map_or(Rgb::ZERO, |x| x.1);
            assert!(((r + tr) - Rgb::ONE).abs().max_element() < 1e-6, "R {r} T {tr}");
        }
    }
}

/// Independent GGX (written out here, not the sampling code): the directional albedo of a rough
/// conductor with F = 1 is ∫ D(h) G2(wo, wi) / (4 cos θo) dωi over the upper hemisphere.
fn ggx_f1_albedo_reference(alpha: f64, wo: Vec3) -> f64 {
    let a2 = alpha * alpha;
    let lambda = |w: Vec3| {
        let z = w.z as f64;
        let t2 = (1.0 - z * z).max(0.0) / (z * z);
        0.5 * ((1.0 + a2 * t2).sqrt() - 1.0)
    };
    let lo = lambda(wo);
    let cfg = Chi2Config { tolerance: 1e-8, ..Default::default() };
    integrate_sphere(
        &|wi: Vec3| {
            if wi.z <= 0.0 {
                return 0.0;
            }
            let h = (wo.as_dvec3() + wi.as_dvec3()).normalize();
            let c2 = h.z * h.z;
            let d = a2 / (PI * (c2 * (a2 - 1.0) + 1.0).powi(2));
            let g2 = 1.0 / (1.0 + lo + lambda(wi));
            d * g2 / (4.0 * wo.z as f64)
        },
        &cfg,
    )
}

#[test]
fn rough_conductor_albedo_matches_independent_integral_and_is_below_one() {
    let mut failures = Vec::new();
    for &r in &[0.2f32, 0.5, 0.75, 1.0] {
        let alpha = (r * r) as f64;
        let b = mr(Rgb::ONE, 1.0, r, 1.0);
        for (k, &t) in [0.0f32, 45.0, 75.0].iter().enumerate() {
            let wo = sph(t, 0.0);
            let reference = ggx_f1_albedo_reference(alpha, wo);
            let (mc, se) = mc_albedo(&b, wo, R, 400_000, 31 + k as u64);
            if (mc[0] - reference).abs() > 4.0 * se[0] + 1e-5 {
                failures.push(format!("r {r} θo {t}: sampled {:.5} ± {:.6} vs integral {reference:.5}", mc[0], se[0]));
            }
            let q = quad_albedo(&b, wo, R)[0];
            if (q - reference).abs() > 1e-4 {
                failures.push(format!("r {r} θo {t}: eval quadrature {q:.6} vs integral {reference:.6}"));
            }
            if alpha >= 0.25 && !(reference < 0.99) {
                failures.push(format!("r {r} θo {t}: albedo {reference} not below 1"));
            }
            // At α = 1 and normal incidence only half of the (cosine-distributed) visible normals
            // reflect above the horizon, so E < 1/2 there.
            if reference > 1.0 + 1e-6 || reference < 0.2 || (r == 1.0 && t == 0.0 && reference >= 0.5) {
                failures.push(format!("r {r} θo {t}: albedo {reference} implausible"));
            }
        }
    }
    // Energy loss grows with roughness (normal incidence).
    let e: Vec<f64> = [0.25f64, 0.5625, 1.0].iter().map(|&a| ggx_f1_albedo_reference(a, Vec3::Z)).collect();
    assert!(e[0] > e[1] && e[1] > e[2], "{e:?}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn smooth_dielectric_obeys_snell_and_eta_squared() {
    let tint = Rgb::new(0.9, 0.8, 0.7);
    for &eta in &[1.33f32, 1.5, 2.4] {
        let b = SurfaceBsdf::Dielectric(Dielectric::smooth(eta, tint));
        for k in 0..=89 {
            for &side in &[1.0f32, -1.0] {
                let wo = sph(k as f32, 0.7) * side;
                let (n_o, n_i) = if side > 0.0 { (1.0, eta) } else { (eta, 1.0) };
                let sin_o = (1.0 - wo.z * wo.z).sqrt();
                let tir = n_o / n_i * sin_o >= 1.0;
                let fr = fresnel::fresnel_dielectric(wo.z, eta);
                assert_eq!(fr.tir, tir);
                // Transmission when possible (u_lobe close to 1), else total internal reflection.
                let s = b.sample(wo, 0.999_999, Vec2::new(0.5, 0.5), R).unwrap();
                if tir {
                    assert_eq!(s.component, Component::SpecularReflection);
                    assert_eq!(s.pdf, 1.0);
                    assert!(b.propagate_specular(Component::SpecularTransmission, wo, R).is_none());
                    continue;
                }
                assert_eq!(s.component, Component::SpecularTransmission);
                let wi = s.wi;
                assert!(wi.z * wo.z < 0.0, "not refracted to the other side");
                let sin_i = (1.0 - wi.z * wi.z).max(0.0).sqrt();
                assert!((n_o * sin_o - n_i * sin_i).abs() < 2e-5, "Snell: {n_o}·{sin_o} vs {n_i}·{sin_i}");
                if sin_o > 1e-3 {
                    // Opposite azimuth, same plane.
                    let a = Vec2::new(wo.x, wo.y).normalize();
                    let c = Vec2::new(wi.x, wi.y).normalize();
                    assert!((a + c).length() < 1e-4, "plane of incidence");
                }
                assert!((s.eta - n_i / n_o).abs() < 1e-6, "eta {} vs {}", s.eta, n_i / n_o);
                assert!((s.pdf - (1.0 - fr.reflectance)).abs() < 1e-6);
                let etap2 = (n_i / n_o) * (n_i / n_o);
                assert!((s.weight - tint / etap2).abs().max_element() < 1e-6, "radiance weight {}", s.weight);
                let si = b.sample(wo, 0.999_999, Vec2::new(0.5, 0.5), I).unwrap();
                assert!((si.weight - tint).abs().max_element() < 1e-6, "importance weight {}", si.weight);
                let (w2, f) = b.propagate_specular(Component::SpecularTransmission, wo, R).unwrap();
                assert!((w2 - wi).length() < 1e-6);
                assert!((f - tint * (1.0 - fr.reflectance) / etap2).abs().max_element() < 1e-6);
                let (_, fi) = b.propagate_specular(Component::SpecularTransmission, wo, I).unwrap();
                assert!((fi - tint * (1.0 - fr.reflectance)).abs().max_element() < 1e-6);
                // Reflection: u_lobe 0 picks it whenever R > 0.
                let s = b.sample(wo, 0.0, Vec2::new(0.5, 0.5), R).unwrap();
                assert_eq!(s.component, Component::SpecularReflection);
                assert!((s.wi - reflect(wo)).length() < 1e-7 && (s.pdf - fr.reflectance).abs() < 1e-7);
                // Reversibility: refracting back gives wo.
                let back = b.propagate_specular(Component::SpecularTransmission, wi, R).unwrap().0;
                assert!((back - wo).length() < 1e-4, "{back} vs {wo}");
            }
        }
    }
}

/// For every model with delta lobes, propagate_specular reproduces the sampled direction and
/// coefficient, and the delta probabilities plus the smooth mass sum to at most 1.
#[test]
fn propagate_specular_agrees_with_sample() {
    let base = Rgb::new(0.7, 0.4, 0.9);
    let mats = [
        mr(base, 0.3, 0.0, 0.8),
        mr(Rgb::ONE, 1.0, 0.0, 1.0),
        SurfaceBsdf::Dielectric(Dielectric::smooth(1.5, base)),
        SurfaceBsdf::Dielectric(Dielectric::smooth(0.8, base)),
        SurfaceBsdf::ThinDielectric(ThinDielectric::smooth(1.5, base)),
        SurfaceBsdf::Mixture(Mixture::new(MetallicRoughness::new(base, 0.2, 0.0, 1.0, Rgb::ONE, 1.5), Interface::Thin(ThinDielectric::smooth(1.5, base)), 0.5)),
        SurfaceBsdf::Mixture(Mixture::new(MetallicRoughness::new(base, 0.2, 0.0, 1.0, Rgb::ONE, 1.5), Interface::Solid(Dielectric::smooth(1.5, base)), 0.7)),
        // A smooth coat over a rough base, over a smooth base (one shared mirror component),
        // and a rough coat over a smooth metal.
        coated(mr_of(base, 0.3, 0.5, 1.0), 0.8, 0.0),
        coated(mr_of(base, 0.3, 0.0, 1.0), 0.8, 0.0),
        coated(mr_of(base, 1.0, 0.0, 1.0), 0.6, 0.4),
    ];
    let mut rng = SequentialRng::new(99);
    let mut seen = std::collections::HashSet::new();
    for (k, b) in mats.iter().enumerate() {
        for _ in 0..20_000 {
            let mut wo = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            if !(b.is_solid_boundary() || matches!(b, SurfaceBsdf::ThinDielectric(_) | SurfaceBsdf::Mixture(_))) {
                wo.z = wo.z.abs();
            }
            if wo.z.abs() < 1e-3 {
                continue;
            }
            for mode in [R, I] {
                let (ul, u) = (rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()));
                if let Some(s) = b.sample(wo, ul, u, mode) {
                    check_sample(b, wo, mode, &s).unwrap_or_else(|e| panic!("material {k}: {e}"));
                    if s.is_delta() {
                        seen.insert((k, s.component));
                    }
                }
            }
        }
    }
    // Every material produced its delta lobes.
    for (k, comps) in [(0, 1), (1, 1), (2, 2), (3, 2), (4, 2), (5, 2), (6, 2), (7, 1), (8, 1), (9, 1)] {
        assert_eq!(seen.iter().filter(|s| s.0 == k).count(), comps, "material {k}: {seen:?}");
    }
}

/// Reflection is reciprocal, f(wo, wi) = f(wi, wo); transmission satisfies the adjoint relation
/// f(wo, wi; radiance) = f(wi, wo; importance) (the η² asymmetry lives in radiance mode only).
#[test]
fn reciprocity_and_adjoint_relation() {
    let mats = [
        mr(Rgb::new(0.8, 0.4, 0.2), 0.4, 0.6, 0.7),
        SurfaceBsdf::Dielectric(Dielectric::rough(1.5, 0.2, Rgb::new(0.9, 0.8, 0.7))),
        SurfaceBsdf::ThinDielectric(ThinDielectric::rough(1.5, 0.3, Rgb::new(0.9, 0.8, 0.7))),
        translucent(mr_of(Rgb::new(0.8, 0.4, 0.2), 0.2, 0.5, 0.8), 0.6, Rgb::new(0.3, 0.9, 0.5)),
    ];
    let mut rng = SequentialRng::new(5);
    let mut checked = 0;
    for b in &mats {
        for _ in 0..20_000 {
            let wo = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            let wi = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            if let SurfaceBsdf::Dielectric(d) = b {
                // Near total internal reflection 1 − F(wo·m) is ill-conditioned in f32: skip.
                if wo.z * wi.z < 0.0 {
                    let etap = if wo.z > 0.0 { d.eta } else { 1.0 / d.eta };
                    let m = (wi * etap + wo).normalize();
                    if fresnel::fresnel_dielectric_f(wo.dot(m), d.eta) > 0.8 {
                        continue;
                    }
                }
            }
            let a = b.eval(wo, wi, R);
            let c = b.eval(wi, wo, I);
            let tol = 2e-4 * a.max_element().max(c.max_element()) + 1e-6;
            assert!((a - c).abs().max_element() <= tol, "{b:?} wo {wo} wi {wi}: {a} vs {c}");
            if wo.z * wi.z > 0.0 {
                let d = b.eval(wi, wo, R);
                assert!((a - d).abs().max_element() <= tol, "reflection reciprocity {a} vs {d}");
            }
            if a.max_element() > 0.0 {
                checked += 1;
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
    // And radiance ≠ importance for refraction by exactly η².
    let d = Dielectric::rough(1.5, 0.2, Rgb::ONE);
    let (wo, wi) = (sph(20.0, 0.0), -sph(10.0, 3.0));
    let (fr, fi) = (d.eval(wo, wi, R), d.eval(wo, wi, I));
    assert!(fi.x > 0.0 && (fr.x * 2.25 - fi.x).abs() < 1e-5 * fi.x, "{fr} {fi}");
}

fn tex(name: &str, v: Vec4) -> Texture {
    Texture { name: name.into(), width: 1, height: 1, texels: vec![v], wrap_s: texture::Wrap::Repeat, wrap_t: texture::Wrap::Repeat }
}

#[test]
fn bsdf_at_maps_gltf_parameters() {
    // The glTF default material: metallic 1, roughness 1.
    let d = MaterialDesc::default();
    match bsdf_at(&d, &[], Vec2::ZERO) {
        SurfaceBsdf::MetallicRoughness(m) => assert!(m.metallic == 1.0 && m.alpha == 1.0 && m.base_color == Rgb::ONE),
        other => panic!("{other:?}"),
    }
    assert_eq!(mapping_description(&d), ("glTF metallic-roughness: GGX α=1 metallic 1".to_string(), vec![]));
    let d = MaterialDesc { metallic: 0.5, roughness: 0.5, ..Default::default() };
    assert_eq!(mapping_description(&d).0, "glTF metallic-roughness: GGX α=0.25 metallic 0.5");
    let d = MaterialDesc { metallic: 0.0, specular: 0.0, ..Default::default() };
    assert_eq!(mapping_description(&d).0, "Lambert (specularFactor 0)");

    // Textures multiply the factors: baseColor RGB, roughness G, metallic B.
    let textures = vec![tex("base", Vec4::new(0.5, 0.25, 1.0, 1.0)), tex("mr", Vec4::new(0.0, 0.5, 0.2, 1.0))];
    let d = MaterialDesc {
        base_color: Rgb::new(0.8, 0.8, 0.5),
        base_color_texture: Some(TextureRef::new(0)),
        metallic: 1.0,
        roughness: 0.8,
        metallic_roughness_texture: Some(TextureRef::new(1)),
        ..Default::default()
    };
    match bsdf_at(&d, &textures, Vec2::new(0.3, 0.7)) {
        SurfaceBsdf::MetallicRoughness(m) => {
            assert!((m.base_color - Rgb::new(0.4, 0.2, 0.5)).abs().max_element() < 1e-6, "{:?}", m.base_color);
            assert!((m.metallic - 0.2).abs() < 1e-6);
            assert!((m.alpha - 0.16).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }
    assert!(mapping_description(&d).0.ends_with("(textured: baseColor, metallicRoughness)"));
    // A missing texture is ignored, not a panic.
    let d2 = MaterialDesc { base_color_texture: Some(TextureRef { tex_coord: 2, ..TextureRef::new(7) }), ..d.clone() };
    let _ = bsdf_at(&d2, &textures, Vec2::ZERO);
    assert!(mapping_description(&d2).1.iter().any(|s| s.contains("TEXCOORD_2")));
    // A rough material stays rough where the roughness texel is 0.
    let zero_r = vec![tex("mr0", Vec4::new(0.0, 0.0, 1.0, 1.0))];
    let d3 = MaterialDesc { roughness: 0.5, metallic_roughness_texture: Some(TextureRef::new(0)), ..Default::default() };
    assert!(matches!(bsdf_at(&d3, &zero_r, Vec2::ZERO), SurfaceBsdf::MetallicRoughness(m) if m.alpha == microfacet::MIN_ALPHA));

    // Transmission with volume → solid dielectric; tint = baseColor.
    let glass = MaterialDesc { metallic: 0.0, roughness: 0.0, transmission: 1.0, thickness: 0.1, base_color: Rgb::new(0.9, 1.0, 0.9), ..Default::default() };
    assert!(matches!(bsdf_at(&glass, &[], Vec2::ZERO), SurfaceBsdf::Dielectric(g) if g.eta == 1.5 && g.alpha == 0.0 && g.tint == glass.base_color));
    assert_eq!(mapping_description(&glass), ("smooth solid dielectric ior 1.5".to_string(), vec![]));
    let frosted = MaterialDesc { roughness: 0.5, ior: 1.33, ..glass.clone() };
    assert!(matches!(bsdf_at(&frosted, &[], Vec2::ZERO), SurfaceBsdf::Dielectric(g) if g.eta == 1.33 && g.alpha == 0.25));
    assert_eq!(mapping_description(&frosted).0, "rough solid dielectric ior 1.33 GGX α=0.25 (Walter 2007)");
    // Without thickness → thin wall.
    let thin = MaterialDesc { thickness: 0.0, ..glass.clone() };
    assert!(matches!(bsdf_at(&thin, &[], Vec2::ZERO), SurfaceBsdf::ThinDielectric(g) if g.alpha == 0.0));
    assert_eq!(mapping_description(&thin).0, "thin dielectric wall ior 1.5");
    // Partial transmission → mixture with w = (1 − m)·t.
    let partial = MaterialDesc { transmission: 0.5, metallic: 0.2, ..thin.clone() };
    match bsdf_at(&partial, &[], Vec2::ZERO) {
        SurfaceBsdf::Mixture(m) => {
            assert!((m.weight - 0.4).abs() < 1e-6);
            assert!((m.opaque.metallic * (1.0 - m.weight) - 0.2).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }
    let (text, issues) = mapping_description(&partial);
    assert!(text.contains("mixed with 0.4 × thin dielectric wall"), "{text}");
    assert!(issues.is_empty(), "{issues:?}");
    // On a solid the partial case is an approximation and says so; KHR_materials_specular on the
    // transmissive part is reported too.
    let partial_solid = MaterialDesc { thickness: 1.0, specular: 0.5, ..partial.clone() };
    let (_, issues) = mapping_description(&partial_solid);
    assert!(issues.iter().any(|s| s.contains("closed solid")), "{issues:?}");
    assert!(issues.iter().any(|s| s.contains("KHR_materials_specular")), "{issues:?}");
    assert!(bsdf_at(&partial_solid, &[], Vec2::ZERO).is_solid_boundary());
    // Out-of-range factors are clamped and reported.
    let wild = MaterialDesc { metallic: 1.5, roughness: -1.0, ..Default::default() };
    let (_, issues) = mapping_description(&wild);
    assert_eq!(issues.len(), 2, "{issues:?}");
    assert!(matches!(bsdf_at(&wild, &[], Vec2::ZERO), SurfaceBsdf::MetallicRoughness(m) if m.metallic == 1.0 && m.alpha == 0.0));
}

/// One-sidedness of the opaque models: nothing from or towards the back.
#[test]
fn opaque_models_are_one_sided() {
    let b = mr(Rgb::ONE, 0.3, 0.5, 1.0);
    let l = SurfaceBsdf::Lambert(Lambert { albedo: Rgb::ONE });
    let mut rng = SequentialRng::new(2);
    for _ in 0..10_000 {
        let w = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        let (up, down) = (Vec3::new(w.x, w.y, w.z.abs()), Vec3::new(w.x, w.y, -w.z.abs()));
        for m in [b, l, mr(Rgb::ONE, 0.5, 0.0, 1.0)] {
            assert_eq!(m.eval(down, up, R), Rgb::ZERO);
            assert_eq!(m.eval(up, down, R), Rgb::ZERO);
            assert_eq!(m.pdf(down, up, R), 0.0);
            assert_eq!(m.pdf(up, down, R), 0.0);
            assert!(m.sample(down, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()), R).is_none());
            if let Some(s) = m.sample(up, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()), R) {
                assert!(s.wi.z > 0.0);
            }
        }
    }
}


/// The metallic-roughness BRDF against the glTF 2.0 Appendix B / KHR_materials_specular formulas
/// written out independently (with the spec's closed-form height-correlated visibility V).
#[test]
fn metallic_roughness_eval_matches_gltf_spec_formula() {
    #[allow(clippy::too_many_arguments)]
    fn reference(base: [f64; 3], metallic: f64, roughness: f64, s: f64, spec_color: [f64; 3], ior: f64, wo: Vec3, wi: Vec3) -> [f64; 3] {
        let (wo, wi) = (wo.as_dvec3(), wi.as_dvec3());
        let h = (wo + wi).normalize();
        let (n_l, n_v, n_h, v_h) = (wi.z, wo.z, h.z, wo.dot(h).abs());
        let a = roughness * roughness;
        let a2 = a * a;
        let d = a2 / (PI * (n_h * n_h * (a2 - 1.0) + 1.0).powi(2));
        let v = 0.5 / (n_l * (n_v * n_v * (1.0 - a2) + a2).sqrt() + n_v * (n_l * n_l * (1.0 - a2) + a2).sqrt());
        let spec = v * d;
        let w5 = (1.0 - v_h).powi(5);
        let f0_ior = ((ior - 1.0) / (ior + 1.0)).powi(2);
        let fr: Vec<f64> = (0..3).map(|c| (f0_ior * spec_color[c]).min(1.0)).map(|f0| f0 + (1.0 - f0) * w5).collect();
        let max_fr = fr.iter().cloned().fold(0.0, f64::max);
        let mut out = [0.0; 3];
        for c in 0..3 {
            let metal = spec * (base[c] + (1.0 - base[c]) * w5);
            let dielectric = (1.0 - s * max_fr) * base[c] / PI + s * fr[c] * spec;
            out[c] = (1.0 - metallic) * dielectric + metallic * metal;
        }
        out
    }
    let mut rng = SequentialRng::new(21);
    let mut n = 0;
    for _ in 0..20_000 {
        let base = [rng.next_f64(), rng.next_f64(), rng.next_f64()];
        let spec_color = [2.0 * rng.next_f64(), rng.next_f64(), 30.0 * rng.next_f64()];
        let (m, r, s, ior) = (rng.next_f64(), 0.1 + 0.9 * rng.next_f64(), rng.next_f64(), 1.0 + 2.0 * rng.next_f64());
        let b = MetallicRoughness::new(
            Vec3::new(base[0] as f32, base[1] as f32, base[2] as f32),
            m as f32,
            r as f32,
            s as f32,
            Vec3::new(spec_color[0] as f32, spec_color[1] as f32, spec_color[2] as f32),
            ior as f32,
        );
        let wo = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        let wi = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        let (wo, wi) = (Vec3::new(wo.x, wo.y, wo.z.abs()), Vec3::new(wi.x, wi.y, wi.z.abs()));
        if wo.z < 1e-3 || wi.z < 1e-3 {
            continue;
        }
        let got = b.eval(wo, wi, R);
        let want = reference(base, m, r, s, spec_color, ior, wo, wi);
        for c in 0..3 {
            assert!((got[c] as f64 - want[c]).abs() <= 1e-4 * want[c].abs() + 1e-6, "ch {c}: {} vs {} ({b:?}, wo {wo}, wi {wi})", got[c], want[c]);
        }
        n += 1;
    }
    assert!(n > 19_000);
}

fn sheened(base: MetallicRoughness, color: Rgb, roughness: f32) -> Sheened {
    Sheened::new(base, color, roughness)
}

/// The Charlie sheen lobe written out independently in f64 from the extension's notes
/// (D, the Λ fit, V) with α = roughness², without colour and cosine.
fn charlie_reference(roughness: f64, wo: Vec3, wi: Vec3) -> f64 {
    let a = roughness * roughness;
    let fit = |x: f64| {
        let t = (1.0 - a) * (1.0 - a);
        let m = |p: f64, q: f64| p * (1.0 - t) + q * t;
        m(21.5473, 25.3245) / (1.0 + m(3.82987, 3.32435) * x.powf(m(0.19823, 0.16801))) + m(-1.97760, -1.27393) * x + m(-4.32054, -4.85967)
    };
    let lambda = |c: f64| if c < 0.5 { fit(c).exp() } else { (2.0 * fit(0.5) - fit(1.0 - c)).exp() };
    let (wo, wi) = (wo.as_dvec3(), wi.as_dvec3());
    let h = (wo + wi).normalize();
    let d = (2.0 + 1.0 / a) * (1.0 - h.z * h.z).max(0.0).powf(0.5 / a) / (2.0 * PI);
    d / ((1.0 + lambda(wo.z) + lambda(wi.z)) * 4.0 * wo.z * wi.z)
}

/// The reference lobe's directional albedo towards `wo` by adaptive quadrature.
fn charlie_albedo_reference(roughness: f64, wo: Vec3) -> f64 {
    let cfg = Chi2Config { tolerance: 1e-7, ..Default::default() };
    integrate_sphere(&|wi: Vec3| if wi.z > 0.0 { charlie_reference(roughness, wo, wi) * wi.z as f64 } else { 0.0 }, &cfg)
}

/// D is a distribution of normals: ∫ D(h) cos θh dωh = 1 over the hemisphere.
#[test]
fn charlie_distribution_is_normalised() {
    let cfg = Chi2Config { tolerance: 1e-8, ..Default::default() };
    for &r in &[0.1f32, 0.3, 0.6, 1.0] {
        let lobe = sheen::CharlieSheen::new(r);
        let total = integrate_sphere(&|h: Vec3| if h.z > 0.0 { (lobe.d(h.z) * h.z) as f64 } else { 0.0 }, &cfg);
        assert!((total - 1.0).abs() < 2e-3, "roughness {r}: ∫ D cos θh = {total}");
    }
}

/// The sheened BRDF against the formula: sheenColor · D·V + base · min(1 − c·E(μo), 1 − c·E(μi)),
/// with D·V and E written out and integrated independently; and the tabulated E against that
/// integral away from the nodes.
#[test]
fn sheen_matches_the_extension_formula_and_its_albedo_table() {
    let mut rng = SequentialRng::new(33);
    let mut failures = Vec::new();
    let mut worst_table = 0.0f64;
    for k in 0..40 {
        let r = 0.15 + 0.85 * rng.next_f32();
        let color = Rgb::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
        let base = mr_of(Rgb::new(rng.next_f32(), rng.next_f32(), rng.next_f32()), rng.next_f32(), 0.2 + 0.8 * rng.next_f32(), 1.0);
        let b = sheened(base, color, r);
        let dir = |rng: &mut SequentialRng| {
            let w = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            Vec3::new(w.x, w.y, w.z.abs().max(0.1)).normalize()
        };
        let (wo, wi) = (dir(&mut rng), dir(&mut rng));
        let (eo, ei) = (charlie_albedo_reference(r as f64, wo), charlie_albedo_reference(r as f64, wi));
        for (e, w) in [(eo, wo), (ei, wi)] {
            let table = b.lobe.albedo(w.z) as f64;
            worst_table = worst_table.max((table - e).abs());
            if (table - e).abs() > 5e-3 {
                failures.push(format!("case {k}: E({:.4}) at roughness {r}: table {table:.5}, integral {e:.5}", w.z));
            }
        }
        let cmax = color.max_element() as f64;
        let scaling = (1.0 - cmax * eo).min(1.0 - cmax * ei).max(0.0);
        let lobe = charlie_reference(r as f64, wo, wi);
        let got = b.eval(wo, wi, R);
        let base_f = base.eval(wo, wi, R);
        for c in 0..3 {
            let (sheen_part, base_part) = (color[c] as f64 * lobe, base_f[c] as f64 * scaling);
            let tol = 1e-3 * sheen_part + 1e-2 * base_f[c] as f64 + 1e-6;
            if (got[c] as f64 - sheen_part - base_part).abs() > tol {
                failures.push(format!("case {k} ch {c}: eval {} vs sheen {sheen_part:.6} + base {base_part:.6}", got[c]));
            }
        }
    }
    eprintln!("worst tabulated albedo error at μ ≥ 0.1: {worst_table:.5}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Sheen over rough and smooth bases, under rough and smooth coats: sampling against pdf.
#[test]
fn chi2_sheen() {
    let base = Rgb::new(0.8, 0.4, 0.2);
    let color = Rgb::new(0.9, 0.6, 0.3);
    let mut cases = Vec::new();
    for &t in &ANGLES {
        let wo = sph(t, 0.3);
        cases.push(case(format!("sheen r .5 over MR r .6 m .3 θo {t}"), SurfaceBsdf::Sheened(sheened(mr_of(base, 0.3, 0.6, 1.0), color, 0.5)), wo, R));
        cases.push(case(format!("sheen r .2 over smooth metal θo {t}"), SurfaceBsdf::Sheened(sheened(mr_of(base, 1.0, 0.0, 1.0), color, 0.2)), wo, I));
        cases.push(case(format!("white sheen r 1 over Lambert θo {t}"), SurfaceBsdf::Sheened(sheened(mr_of(base, 0.0, 0.7, 0.0), Rgb::ONE, 1.0)), wo, R));
        let under = sheened(mr_of(base, 0.0, 0.6, 1.0), color, 0.4);
        cases.push(case(format!("coat r .3 over sheen r .4 θo {t}"), SurfaceBsdf::CoatedSheen(Coated::new(under, 1.0, 0.3)), wo, R));
        let smooth_under = sheened(mr_of(base, 0.5, 0.0, 1.0), color, 0.7);
        cases.push(case(format!("smooth coat over sheen over a smooth base θo {t}"), SurfaceBsdf::CoatedSheen(Coated::new(smooth_under, 0.6, 0.0)), wo, R));
    }
    run_chi2(&cases, 1_000_000);
}

/// Over a black base the sheen is all there is: its albedo is sheenColor · E(μo) by sampling and
/// by quadrature. Over white Lambert the layered albedo stays at most 1 where E ≤ 1, and over a
/// white mirror the mirror keeps exactly 1 − E(μo), so that the whole reflects 1.
#[test]
fn sheen_albedo_scaling_conserves_energy() {
    let black = mr_of(Rgb::ZERO, 0.0, 0.5, 0.0);
    let white_lambert = mr_of(Rgb::ONE, 0.0, 0.5, 0.0);
    let mirror = mr_of(Rgb::ONE, 1.0, 0.0, 1.0);
    let mut failures = Vec::new();
    let mut seed = 500;
    for &r in &[0.3f32, 0.6, 1.0] {
        for &t in &[0.0f32, 50.0, 80.0] {
            let wo = sph(t, 0.1);
            let e = charlie_albedo_reference(r as f64, wo);
            seed += 1;
            let over_black = SurfaceBsdf::Sheened(sheened(black, Rgb::splat(0.8), r));
            let (mc, se) = mc_albedo(&over_black, wo, R, 200_000, seed);
            let q = quad_albedo_channels(&over_black, wo, R, 1)[0];
            if (mc[0] - 0.8 * e).abs() > 4.0 * se[0] + 1e-6 || (q - 0.8 * e).abs() > 2e-3 {
                failures.push(format!("over black r {r} θo {t}: sampled {:.5} ± {:.5}, quadrature {q:.5}, want {:.5}", mc[0], se[0], 0.8 * e));
            }
            let over_white = SurfaceBsdf::Sheened(sheened(white_lambert, Rgb::ONE, r));
            let (mc, se) = mc_albedo(&over_white, wo, R, 200_000, seed + 100);
            let q = quad_albedo_channels(&over_white, wo, R, 1)[0];
            if (mc[0] - q).abs() > 4.0 * se[0] + 2e-4 || q > 1.0 + 1e-3 || q < e {
                failures.push(format!("over white Lambert r {r} θo {t}: sampled {:.5} ± {:.5}, quadrature {q:.5}, sheen alone {e:.5}", mc[0], se[0]));
            }
            let over_mirror = sheened(mirror, Rgb::ONE, r);
            let (_, k) = over_mirror.propagate_specular(Component::SpecularReflection, wo, R).expect("the mirror stays");
            let want = 1.0 - over_mirror.lobe.albedo(wo.z);
            if (k - Rgb::splat(want)).abs().max_element() > 1e-6 {
                failures.push(format!("over a mirror r {r} θo {t}: mirror coefficient {k}, want {want}"));
            }
            let (mc, se) = mc_albedo(&SurfaceBsdf::Sheened(over_mirror), wo, R, 200_000, seed + 200);
            if (mc[0] - 1.0).abs() > 4.0 * se[0] + 5e-3 {
                failures.push(format!("over a mirror r {r} θo {t}: albedo {:.5} ± {:.5}, want 1 (table error allowed 5e-3)", mc[0], se[0]));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// KHR_materials_sheen in `bsdf_at`: a black sheen colour is no layer, a coloured one layers the
/// base, under a coat when there is one; textures multiply colour (RGB) and roughness (A).
#[test]
fn bsdf_at_maps_sheen() {
    let plain = MaterialDesc { metallic: 0.0, roughness: 0.5, ..Default::default() };
    assert!(matches!(bsdf_at(&plain, &[], Vec2::ZERO), SurfaceBsdf::MetallicRoughness(_)));
    let velvet = MaterialDesc { sheen_color: Rgb::new(0.8, 0.2, 0.4), sheen_roughness: 0.5, ..plain.clone() };
    match bsdf_at(&velvet, &[], Vec2::ZERO) {
        SurfaceBsdf::Sheened(s) => assert!(s.color == velvet.sheen_color && s.lobe.roughness == 0.5 && s.base.alpha == 0.25),
        other => panic!("{other:?}"),
    }
    assert!(uniform_bsdf(&velvet).is_some());
    let (text, issues) = mapping_description(&velvet);
    assert!(text.ends_with(", under a Charlie sheen colour (0.8, 0.2, 0.4) roughness 0.5"), "{text}");
    assert!(issues.is_empty(), "{issues:?}");
    let coated_velvet = MaterialDesc { clearcoat: 0.5, clearcoat_roughness: 0.2, sheen_roughness: 0.0, ..velvet.clone() };
    assert!(matches!(bsdf_at(&coated_velvet, &[], Vec2::ZERO), SurfaceBsdf::CoatedSheen(c) if c.weight == 0.5 && c.base.lobe.roughness == sheen::MIN_SHEEN_ROUGHNESS));
    let text = mapping_description(&coated_velvet).0;
    assert!(text.contains("sheen colour (0.8, 0.2, 0.4) roughness 0 (taken as 0.07), under a clear coat 0.5"), "{text}");
    let textures = vec![tex("sheen", Vec4::new(0.5, 1.0, 0.25, 0.5))];
    let textured = MaterialDesc { sheen_color_texture: Some(TextureRef::new(0)), sheen_roughness_texture: Some(TextureRef::new(0)), ..velvet.clone() };
    assert!(uniform_bsdf(&textured).is_none());
    match bsdf_at(&textured, &textures, Vec2::ZERO) {
        SurfaceBsdf::Sheened(s) => assert!((s.color - Rgb::new(0.4, 0.2, 0.1)).abs().max_element() < 1e-6 && (s.lobe.roughness - 0.25).abs() < 1e-6, "{s:?}"),
        other => panic!("{other:?}"),
    }
}

fn anisotropic(base: MetallicRoughness, roughness: f32, strength: f32, degrees: f32) -> Anisotropic {
    Anisotropic::new(base, roughness, strength, Vec2::from_angle(degrees.to_radians()))
}

/// The anisotropic distribution stays a distribution of normals (∫ D cos θm = 1) and its
/// visible normals from any direction integrate to 1.
#[test]
fn anisotropic_ggx_is_normalised() {
    let cfg = Chi2Config { tolerance: 1e-8, ..Default::default() };
    for &(ax, ay) in &[(0.6f32, 0.1f32), (1.0, 0.05), (0.3, 0.8)] {
        let g = microfacet::AnisotropicGgx::new(ax, ay);
        let total = integrate_sphere(&|m: Vec3| if m.z > 0.0 { (g.d(m) * m.z) as f64 } else { 0.0 }, &cfg);
        assert!((total - 1.0).abs() < 2e-3, "α {ax}, {ay}: ∫ D cos θm = {total}");
        for w in [sph(40.0, 0.3), sph(80.0, 1.9)] {
            let visible = integrate_sphere(&|m: Vec3| if m.z > 0.0 { g.visible_pdf(w, m) as f64 } else { 0.0 }, &cfg);
            assert!((visible - 1.0).abs() < 2e-3, "α {ax}, {ay}, w {w}: ∫ D_w = {visible}");
        }
    }
}

/// KHR_materials_anisotropy's formulas written out independently (the extension's D and V with
/// T = the direction, B = N × T, Schlick F, the glTF mix), against `Anisotropic::eval` at
/// random directions, strengths, rotations and roughnesses.
#[test]
fn anisotropic_eval_matches_the_extension_formula() {
    let mut rng = SequentialRng::new(47);
    let mut n = 0;
    for _ in 0..20_000 {
        let base = [rng.next_f64(), rng.next_f64(), rng.next_f64()];
        let (m, r, strength, angle) = (rng.next_f64(), 0.05 + 0.95 * rng.next_f64(), rng.next_f64(), 2.0 * PI * rng.next_f64());
        let mr = MetallicRoughness::new(Vec3::new(base[0] as f32, base[1] as f32, base[2] as f32), m as f32, r as f32, 1.0, Rgb::ONE, 1.5);
        let b = Anisotropic::new(mr, r as f32, strength as f32, Vec2::from_angle(angle as f32));
        let wo = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        let wi = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        let (wo, wi) = (Vec3::new(wo.x, wo.y, wo.z.abs()), Vec3::new(wi.x, wi.y, wi.z.abs()));
        if wo.z < 1e-2 || wi.z < 1e-2 {
            continue;
        }
        let (v, l) = (wo.as_dvec3(), wi.as_dvec3());
        let h = (v + l).normalize();
        let t = crate::glam::DVec3::new(angle.cos(), angle.sin(), 0.0);
        let bt = crate::glam::DVec3::Z.cross(t);
        let ab = (r * r).max(microfacet::MIN_ALPHA as f64);
        let at = r * r * (1.0 - strength * strength) + strength * strength;
        let a2 = at * ab;
        let f = crate::glam::DVec3::new(ab * t.dot(h), at * bt.dot(h), a2 * h.z);
        let w2 = a2 / f.dot(f);
        let d = a2 * w2 * w2 / PI;
        let ggx_v = l.z * crate::glam::DVec3::new(at * t.dot(v), ab * bt.dot(v), v.z).length();
        let ggx_l = v.z * crate::glam::DVec3::new(at * t.dot(l), ab * bt.dot(l), l.z).length();
        let vis = 0.5 / (ggx_v + ggx_l);
        let w5 = (1.0 - v.dot(h)).powi(5);
        let f0 = 0.04;
        let fr = f0 + (1.0 - f0) * w5;
        let got = b.eval(wo, wi, R);
        for c in 0..3 {
            let metal = (base[c] + (1.0 - base[c]) * w5) * vis * d;
            let dielectric = (1.0 - fr) * base[c] / PI + fr * vis * d;
            let want = (1.0 - m) * dielectric + m * metal;
            assert!((got[c] as f64 - want).abs() <= 2e-4 * want + 1e-6, "ch {c}: {} vs {want} ({b:?}, wo {wo}, wi {wi})", got[c]);
        }
        n += 1;
    }
    assert!(n > 18_000, "{n}");
}

/// At strength 0 the anisotropic model is the glTF model, whatever its direction.
#[test]
fn anisotropy_of_strength_zero_is_the_isotropic_model() {
    let mut rng = SequentialRng::new(8);
    for _ in 0..2000 {
        let base = mr_of(Rgb::new(rng.next_f32(), rng.next_f32(), rng.next_f32()), rng.next_f32(), 0.1 + 0.9 * rng.next_f32(), rng.next_f32());
        let b = anisotropic(base, base.alpha.sqrt(), 0.0, 360.0 * rng.next_f32());
        let wo = sph(85.0 * rng.next_f32(), 6.0 * rng.next_f32());
        let wi = sph(85.0 * rng.next_f32(), 6.0 * rng.next_f32());
        let (f, g) = (b.eval(wo, wi, R), base.eval(wo, wi, R));
        assert!((f - g).abs().max_element() <= 1e-4 * g.max_element() + 1e-6, "{f} vs {g}");
        assert!((b.pdf(wo, wi, R) - base.pdf(wo, wi, R)).abs() <= 1e-4 * base.pdf(wo, wi, R) + 1e-6);
    }
}

/// Anisotropic metal and dielectric, along and turned off the tangent, from a smooth base,
/// and under a coat: sampling against pdf.
#[test]
fn chi2_anisotropic() {
    let base = Rgb::new(0.8, 0.4, 0.2);
    let mut cases = Vec::new();
    for &t in &ANGLES {
        let wo = sph(t, 0.3);
        let aniso = |m: f32, r: f32, s: f32, deg: f32| anisotropic(mr_of(base, m, r, 1.0), r, s, deg);
        cases.push(case(format!("brushed metal r .3 s .8 along θo {t}"), SurfaceBsdf::Anisotropic(aniso(1.0, 0.3, 0.8, 0.0)), wo, R));
        cases.push(case(format!("metal r .5 s .5 at 30° θo {t}"), SurfaceBsdf::Anisotropic(aniso(1.0, 0.5, 0.5, 30.0)), wo, I));
        cases.push(case(format!("smooth dielectric s .9 at 120° θo {t}"), SurfaceBsdf::Anisotropic(aniso(0.0, 0.0, 0.9, 120.0)), wo, R));
        cases.push(case(format!("coat r .2 over metal r .4 s .7 at 60° θo {t}"), SurfaceBsdf::CoatedAnisotropic(Coated::new(aniso(1.0, 0.4, 0.7, 60.0), 0.8, 0.2)), wo, R));
    }
    run_chi2(&cases, 1_000_000);
}

/// White furnace: a white anisotropic metal reflects at most what it receives, and sampling
/// and quadrature agree on how much.
#[test]
fn anisotropic_metal_conserves_energy() {
    let mut failures = Vec::new();
    for (k, &(r, s, deg)) in [(0.2f32, 0.9f32, 0.0f32), (0.5, 0.6, 45.0), (0.0, 1.0, 90.0)].iter().enumerate() {
        let b = SurfaceBsdf::Anisotropic(anisotropic(mr_of(Rgb::ONE, 1.0, r, 1.0), r, s, deg));
        for (j, &t) in [0.0f32, 50.0, 80.0].iter().enumerate() {
            let wo = sph(t, 0.7);
            let (mc, se) = mc_albedo(&b, wo, R, 200_000, 300 + 10 * k as u64 + j as u64);
            let q = quad_albedo_channels(&b, wo, R, 1)[0];
            if (mc[0] - q).abs() > 4.0 * se[0] + 2e-4 || q > 1.0 + 2e-4 || q < 0.3 {
                failures.push(format!("r {r} s {s} {deg}° θo {t}: sampled {:.5} ± {:.5}, quadrature {q:.5}", mc[0], se[0]));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// KHR_materials_anisotropy in `bsdf_at`: strength and rotation, the texture's direction turned
/// by the rotation and its strength, a coat over it, and no anisotropy under a sheen.
#[test]
fn bsdf_at_maps_anisotropy() {
    let brushed = MaterialDesc { metallic: 1.0, roughness: 0.5, anisotropy_strength: 0.6, anisotropy_rotation: std::f32::consts::FRAC_PI_2, ..Default::default() };
    match bsdf_at(&brushed, &[], Vec2::ZERO) {
        SurfaceBsdf::Anisotropic(a) => {
            assert!((a.direction - Vec2::Y).length() < 1e-6, "{}", a.direction);
            assert!((a.ggx.alpha_x - (0.25 * 0.64 + 0.36)).abs() < 1e-6 && a.ggx.alpha_y == 0.25, "{:?}", a.ggx);
        }
        other => panic!("{other:?}"),
    }
    assert!(uniform_bsdf(&brushed).is_some());
    let text = mapping_description(&brushed).0;
    assert_eq!(text, "glTF metallic-roughness: anisotropic GGX α=0.52 along 90° from the tangent, α=0.25 across, metallic 1");
    // A texel (0.5 + 0.5 cos 30°, 0.5 + 0.5 sin 30°, 0.5): direction 30° turned by 90°, strength halved.
    let c30 = 30f32.to_radians();
    let textures = vec![tex("direction", Vec4::new(0.5 + 0.5 * c30.cos(), 0.5 + 0.5 * c30.sin(), 0.5, 1.0))];
    let textured = MaterialDesc { anisotropy_texture: Some(TextureRef::new(0)), ..brushed.clone() };
    assert!(uniform_bsdf(&textured).is_none());
    match bsdf_at(&textured, &textures, Vec2::ZERO) {
        SurfaceBsdf::Anisotropic(a) => {
            assert!((a.direction - Vec2::from_angle(120f32.to_radians())).length() < 1e-5, "{}", a.direction);
            assert!((a.ggx.alpha_x - (0.25 * 0.91 + 0.09)).abs() < 1e-5, "{:?}", a.ggx);
        }
        other => panic!("{other:?}"),
    }
    let coated = MaterialDesc { clearcoat: 1.0, ..brushed.clone() };
    assert!(matches!(bsdf_at(&coated, &[], Vec2::ZERO), SurfaceBsdf::CoatedAnisotropic(_)));
    let sheened_too = MaterialDesc { sheen_color: Rgb::ONE, ..brushed.clone() };
    assert!(matches!(bsdf_at(&sheened_too, &[], Vec2::ZERO), SurfaceBsdf::Sheened(_)));
}

fn translucent(base: MetallicRoughness, dt: f32, color: Rgb) -> SurfaceBsdf {
    SurfaceBsdf::Translucent(Translucent::new(base, dt, color))
}

#[test]
fn chi2_translucent() {
    let base = Rgb::new(0.8, 0.6, 0.3);
    let color = Rgb::new(0.4, 0.9, 0.5);
    let mut cases = Vec::new();
    for &t in &ANGLES {
        for side in [1.0f32, -1.0] {
            let wo = sph(t, 0.7) * side;
            let label = if side > 0.0 { "front" } else { "back" };
            cases.push(case(format!("translucent r .5 m .2 dt .6 {label} θo {t}"), translucent(mr_of(base, 0.2, 0.5, 1.0), 0.6, color), wo, R));
            cases.push(case(format!("translucent smooth dt .4 {label} θo {t}"), translucent(mr_of(base, 0.0, 0.0, 1.0), 0.4, color), wo, I));
            cases.push(case(format!("translucent Lambert dt 1 {label} θo {t}"), translucent(mr_of(base, 0.0, 1.0, 0.0), 1.0, color), wo, R));
        }
    }
    run_chi2(&cases, 1_000_000);
}

/// KHR_materials_diffuse_transmission's formula: the diffuse base's share (1 − m)(1 − s·max F)
/// goes to reflection times (1 − dt)·baseColor and to transmission times dt·color, with F at the
/// half vector of wo and wi mirrored to wo's side; the specular lobe is the plain model's; the
/// surface is the same seen from either side. A white, non-specular sheet with any dt reflects
/// and transmits exactly everything.
#[test]
fn translucent_follows_the_extension() {
    let base_color = Rgb::new(0.8, 0.6, 0.3);
    let color = Rgb::new(0.4, 0.9, 0.5);
    let (dt, m) = (0.35, 0.25);
    let base = mr_of(base_color, m, 0.6, 1.0);
    let b = translucent(base, dt, color);
    let plain = SurfaceBsdf::MetallicRoughness(base);
    let mut rng = SequentialRng::new(3);
    for _ in 0..2000 {
        let wo = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        let wi = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        if wo.z.abs() < 1e-3 || wi.z.abs() < 1e-3 {
            continue;
        }
        // Seen from wo's side.
        let s = wo.z.signum();
        let (o, i) = (wo * s, wi * s);
        let got = b.eval(wo, wi, R);
        let expected = if i.z > 0.0 {
            let (kd, _) = base.coefficients(o.dot((o + i).normalize()));
            plain.eval(o, i, R) - kd * (dt / std::f32::consts::PI)
        } else {
            let mirrored = Vec3::new(i.x, i.y, -i.z);
            let (weight, _) = base.diffuse_weight_and_specular(o.dot((o + mirrored).normalize()));
            color * (dt * weight / std::f32::consts::PI)
        };
        assert!((got - expected).abs().max_element() <= 1e-5 * expected.max_element().max(1e-3), "wo {wo} wi {wi}: {got} vs {expected}");
    }
    for (dt, r) in [(0.0f32, 1.0f32), (0.3, 0.5), (1.0, 0.0)] {
        let sheet = translucent(mr_of(Rgb::ONE, 0.0, r, 0.0), dt, Rgb::ONE);
        for t in [0.0f32, 40.0, 80.0] {
            for wo in [sph(t, 0.2), -sph(t, 0.2)] {
                let a = quad_albedo(&sheet, wo, R);
                assert!((a[0] - 1.0).abs() < 1e-4, "dt {dt} r {r} wo {wo}: albedo {}", a[0]);
                // Of which the transmitted part is dt.
                let cfg = Chi2Config::default();
                let through = integrate_sphere(&|wi: Vec3| if wi.z * wo.z < 0.0 { (sheet.eval(wo, wi, R)[0] * wi.z.abs()) as f64 } else { 0.0 }, &cfg);
                assert!((through - dt as f64).abs() < 1e-4, "dt {dt}: transmitted {through}");
            }
        }
    }
}

#[test]
fn chi2_iridescent() {
    let mut cases = Vec::new();
    for &t in &ANGLES {
        let film = |m: f32, r: f32, nm: f32| SurfaceBsdf::Iridescent(Iridescent::new(mr_of(Rgb::new(0.7, 0.5, 0.3), m, r, 1.0), 0.8, 1.4, nm));
        cases.push(case(format!("iridescent r .4 m .3 350 nm θo {t}"), film(0.3, 0.4, 350.0), sph(t, 0.4), R));
        cases.push(case(format!("iridescent smooth m 0 600 nm θo {t}"), film(0.0, 0.0, 600.0), sph(t, 0.4), I));
    }
    run_chi2(&cases, 1_000_000);
}

#[test]
fn a_material_at_a_time_holds_every_animated_value_then_and_no_keys() {
    let ramp = |a: f32, b: f32| Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![a, b] };
    let mut desc = MaterialDesc { emission: Rgb::splat(2.0), alpha: 0.5, alpha_mode: AlphaMode::Blend, ..MaterialDesc::default() };
    desc.factor_keys = Some(Box::new(FactorKeys { roughness: Some(ramp(0.2, 0.6)), ..FactorKeys::default() }));
    desc.emission_keys = Some(Box::new(KeyedColor { scale_keys: Some(ramp(0.0, 4.0)), ..KeyedColor::constant(Rgb::splat(2.0)) }));
    desc.alpha_keys = Some(Box::new(ramp(1.0, 0.0)));
    let at = desc.at_time(0.25);
    assert!((at.roughness - 0.3).abs() < 1e-6 && (at.alpha - 0.75).abs() < 1e-6, "{} {}", at.roughness, at.alpha);
    assert_eq!(at.emission, Rgb::splat(2.0));
    assert!(at.factor_keys.is_none() && at.emission_keys.is_none() && at.alpha_keys.is_none());
    assert_eq!((at.metallic, at.base_color, at.alpha_mode), (desc.metallic, desc.base_color, desc.alpha_mode));
    // The alpha keys decide whether rays may cross, whatever the static alpha.
    let mut opaque_now = MaterialDesc { alpha: 1.0, alpha_mode: AlphaMode::Blend, ..MaterialDesc::default() };
    assert!(!opaque_now.has_cutouts());
    opaque_now.alpha_keys = Some(Box::new(ramp(1.0, 0.0)));
    assert!(opaque_now.has_cutouts());
    assert_eq!(opaque_now.alpha_mask_at(0.75).map(|m| m.alpha), Some(0.25));
}
