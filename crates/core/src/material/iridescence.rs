//! KHR_materials_iridescence: a thin dielectric film on the glTF model (soap bubbles, oil,
//! insect wings, Blender's "thin film"). Its interference replaces the specular Fresnel term:
//!
//! ```text
//! dielectric F = mix(s · Schlick(F0, VdotH), F_film(s · F0), iridescence)
//! metal F      = mix(Schlick(baseColor, VdotH), F_film(baseColor), iridescence)
//! ```
//!
//! and the diffuse base keeps 1 − max(dielectric F) of the light, as with KHR_materials_specular.
//! F_film is the extension's implementation of Belcour and Barla (2017): Schlick reflectances
//! at the two interfaces (air–film at VdotH, film–base after refraction into the film), the
//! first two orders of the Airy series, and the spectral integration done analytically against
//! Gaussian fits of the CIE sensitivities, converted to Rec.709. Everything else (lobes,
//! sampling) is the glTF model's, with these coefficients.

use super::bsdf::{reflect, smooth_reflection_sample, Bsdf, BsdfSample, Component, TransportMode};
use super::fresnel::{schlick, schlick_f};
use super::metallic_roughness::{Drawn, MetallicRoughness};
use super::microfacet::Ggx;
use crate::math::{max_component, Rgb, Vec2, Vec3};
use std::f32::consts::PI;

/// The film over the base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThinFilm {
    /// iridescenceFactor × its texture: how much of the Fresnel term is the film's.
    pub strength: f32,
    /// iridescenceIor.
    pub ior: f32,
    /// The film's thickness in nanometres.
    pub thickness: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iridescent {
    pub base: MetallicRoughness,
    pub film: ThinFilm,
}

/// (1 − √F0) / (1 + √F0) inverted: the index of refraction a normal-incidence reflectance F0
/// means against air (kept below the 1.0 reflectance that would make it infinite).
fn ior_from_f0(f0: f32) -> f32 {
    let s = (f0 + 1e-4).min(0.9999).sqrt();
    (1.0 + s) / (1.0 - s)
}

fn f0_between(transmitted: f32, incident: f32) -> f32 {
    let r = (transmitted - incident) / (transmitted + incident);
    r * r
}

/// The analytic spectral integral of cos(2π·`opd`/λ + shift) (`opd` in nm; one shift per
/// channel, each X, Y, Z taking its channel's) against the CIE sensitivities, normalised so
/// that a flat spectrum has Y = 1 (the extension's Gaussian fit in wavenumber).
fn sensitivity_xyz(opd: f32, shift: Rgb) -> [f64; 3] {
    let phase = 2.0 * std::f64::consts::PI * opd as f64 * 1e-9;
    let val = [5.4856e-13f64, 4.4201e-13, 5.2481e-13];
    let pos = [1.6810e+06f64, 1.7953e+06, 2.2084e+06];
    let var = [4.3278e+09f64, 9.3046e+09, 6.6121e+09];
    let shift = [shift.x as f64, shift.y as f64, shift.z as f64];
    let mut xyz = [0.0f64; 3];
    for i in 0..3 {
        xyz[i] = val[i] * (2.0 * std::f64::consts::PI * var[i]).sqrt() * (pos[i] * phase + shift[i]).cos() * (-phase * phase * var[i]).exp();
    }
    xyz[0] += 9.7470e-14 * (2.0 * std::f64::consts::PI * 4.5282e+09f64).sqrt() * (2.2399e+06 * phase + shift[0]).cos() * (-4.5282e+09 * phase * phase).exp();
    xyz.map(|v| v / 1.0685e-7)
}

/// `sensitivity_xyz` in Rec.709.
fn sensitivity(opd: f32, shift: Rgb) -> Rgb {
    let [x, y, z] = sensitivity_xyz(opd, shift);
    Rgb::new(
        (3.2404542 * x - 1.5371385 * y - 0.4985314 * z) as f32,
        (-0.9692660 * x + 1.8760108 * y + 0.0415560 * z) as f32,
        (0.0556434 * x - 0.2040259 * y + 1.0572252 * z) as f32,
    )
}

/// The film's reflectance at cos θ1 = `cos1` (VdotH) in air, over a base whose normal-incidence
/// reflectance is `base_f0` (per channel).
pub fn film_fresnel(film_ior: f32, thickness: f32, base_f0: Rgb, cos1: f32) -> Rgb {
    let outside = 1.0f32;
    let cos1 = cos1.abs().min(1.0);
    // Refraction into the film; total internal reflection reflects everything.
    let sin2_sq = (outside / film_ior).powi(2) * (1.0 - cos1 * cos1);
    let cos2_sq = 1.0 - sin2_sq;
    if cos2_sq < 0.0 {
        return Rgb::ONE;
    }
    let cos2 = cos2_sq.sqrt();
    // First interface, air to film, and its transmission both ways.
    let r12 = schlick_f(f0_between(film_ior, outside), 1.0, cos1);
    let t121 = 1.0 - r12;
    // Second interface, film to base.
    let base_ior = Rgb::new(ior_from_f0(base_f0.x), ior_from_f0(base_f0.y), ior_from_f0(base_f0.z));
    let r1 = Rgb::new(f0_between(base_ior.x, film_ior), f0_between(base_ior.y, film_ior), f0_between(base_ior.z, film_ior));
    let r23 = schlick(r1, 1.0, cos2);
    // Phase shifts: π where light reflects off a lower index.
    let phi12 = if film_ior < outside { PI } else { 0.0 };
    let phi21 = PI - phi12;
    let phi23 = Rgb::new(
        if base_ior.x < film_ior { PI } else { 0.0 },
        if base_ior.y < film_ior { PI } else { 0.0 },
        if base_ior.z < film_ior { PI } else { 0.0 },
    );
    let phi = Rgb::splat(phi21) + phi23;
    let opd = 2.0 * film_ior * thickness * cos2;
    let r123 = (r23 * r12).clamp(Rgb::splat(1e-5), Rgb::splat(0.9999));
    let amplitude = Rgb::new(r123.x.sqrt(), r123.y.sqrt(), r123.z.sqrt());
    let rs = r23 * (t121 * t121) / (Rgb::ONE - r123);
    let mut reflectance = Rgb::splat(r12) + rs;
    let mut cm = rs - Rgb::splat(t121);
    for m in 1..=2 {
        cm *= amplitude;
        reflectance += cm * sensitivity(m as f32 * opd, phi * m as f32) * 2.0;
    }
    // A reflectance: the truncated series can overshoot 1 by about 1e-4 over a white base.
    reflectance.clamp(Rgb::ZERO, Rgb::ONE)
}

impl Iridescent {
    pub fn new(base: MetallicRoughness, strength: f32, ior: f32, thickness: f32) -> Self {
        let clean = |v: f32, lo: f32, default: f32| if v.is_finite() { v.max(lo) } else { default };
        let film = ThinFilm { strength: clean(strength, 0.0, 0.0).min(1.0), ior: clean(ior, 1.0, 1.3), thickness: clean(thickness, 0.0, 400.0) };
        Iridescent { base, film }
    }

    /// The diffuse and specular coefficients at VdotH = `c` (see the module's formula).
    #[inline]
    pub fn coefficients(&self, c: f32) -> (Rgb, Rgb) {
        let b = &self.base;
        let (m, s, k) = (b.metallic, b.specular, self.film.strength);
        // The film's share, over a base of normal reflectance `f0`; skipped where it has none.
        let film = |f0: Rgb| if k > 0.0 { film_fresnel(self.film.ior, self.film.thickness, f0, c) * k } else { Rgb::ZERO };
        let dielectric = if m < 1.0 { schlick(b.f0, 1.0, c) * (s * (1.0 - k)) + film(b.f0 * s) } else { Rgb::ZERO };
        let metal = if m > 0.0 { schlick(b.base_color, 1.0, c) * (1.0 - k) + film(b.base_color) } else { Rgb::ZERO };
        let kd = b.base_color * ((1.0 - m) * (1.0 - max_component(dielectric))).max(0.0);
        (kd, dielectric * (1.0 - m) + metal * m)
    }

    fn ggx(&self) -> Ggx {
        Ggx::new(self.base.alpha)
    }
}

impl Bsdf for Iridescent {
    fn eval(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> Rgb {
        self.base.eval_coefficients(self.ggx(), |c| self.coefficients(c), wo, wi)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        self.base.pdf_coefficients(self.ggx(), |c| self.coefficients(c), wo, wi)
    }

    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        match self.base.draw_coefficients(self.ggx(), |c| self.coefficients(c), wo, u_lobe, u)? {
            Drawn::Smooth(wi, component) => smooth_reflection_sample(self, wo, wi, component, mode),
            Drawn::Mirror(sample) => Some(sample),
        }
    }

    fn has_smooth(&self) -> bool {
        self.base.has_smooth()
    }

    fn propagate_specular(&self, c: Component, wo: Vec3, _mode: TransportMode) -> Option<(Vec3, Rgb)> {
        if c != Component::SpecularReflection || !self.base.is_delta() || wo.z <= 0.0 {
            return None;
        }
        Some((reflect(wo), self.coefficients(wo.z).1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CIE 1931 colour matching functions by the multi-lobe fit of Wyman, Sloan and Shirley
    /// (JCGT 2013), independent of the extension's wavenumber fit.
    fn cmf(lambda: f64) -> [f64; 3] {
        let g = |mu: f64, s1: f64, s2: f64| {
            let t = (lambda - mu) / if lambda < mu { s1 } else { s2 };
            (-0.5 * t * t).exp()
        };
        [
            1.056 * g(599.8, 37.9, 31.0) + 0.362 * g(442.0, 16.0, 26.7) - 0.065 * g(501.1, 20.4, 26.2),
            0.821 * g(568.8, 46.9, 40.5) + 0.286 * g(530.9, 16.3, 31.1),
            1.217 * g(437.0, 11.8, 36.0) + 0.681 * g(459.0, 26.0, 13.8),
        ]
    }

    /// ∫ cos(2π·opd/λ + shift)·cmf(λ) dλ / ∫ ȳ dλ by quadrature over 360–830 nm.
    fn spectral_reference(opd: f64, shift: f64) -> [f64; 3] {
        let (a, b, n) = (360.0, 830.0, 20_000);
        let h = (b - a) / n as f64;
        let (mut xyz, mut y_norm) = ([0.0f64; 3], 0.0);
        for k in 0..n {
            let lambda = a + (k as f64 + 0.5) * h;
            let c = cmf(lambda);
            let wave = (2.0 * std::f64::consts::PI * opd / lambda + shift).cos();
            for i in 0..3 {
                xyz[i] += wave * c[i] * h;
            }
            y_norm += c[1] * h;
        }
        xyz.map(|v| v / y_norm)
    }

    #[test]
    fn the_spectral_integration_matches_a_quadrature_of_the_cie_functions() {
        // The two fits of the colour matching functions differ by a few percent of their peaks:
        // measured, up to 0.024 in X, Y or Z for path differences to 800 nm and 0.06 at 2000 nm
        // (the second order of a 400 nm film). Doubling the path difference, or a phase in the
        // wrong unit, moves the answer by far more once the path difference reaches a
        // wavelength.
        for opd in [0.0f32, 150.0, 300.0, 500.0, 800.0, 1200.0, 2000.0] {
            for shift in [0.0f32, PI, 1.0] {
                let got = sensitivity_xyz(opd, Rgb::splat(shift));
                let want = spectral_reference(opd as f64, shift as f64);
                let tolerance = if opd <= 800.0 { 0.03 } else { 0.07 };
                for i in 0..3 {
                    assert!((got[i] - want[i]).abs() < tolerance, "opd {opd} nm, shift {shift}, channel {i}: {} vs {}", got[i], want[i]);
                }
                if opd >= 300.0 {
                    let doubled = spectral_reference(2.0 * opd as f64, shift as f64);
                    assert!((0..3).any(|i| (got[i] - doubled[i]).abs() > 0.1), "opd {opd}: the test cannot tell a doubled path difference");
                }
            }
        }
    }

    #[test]
    fn a_film_of_the_outside_index_is_the_bare_base() {
        // No contrast at the top interface: at normal incidence the film reflects what the
        // base does, up to the series' terms that the extension keeps by clamping the compound
        // reflectance at 1e-5: 2·√1e-5·(1 − F0) times a sensitivity of order 1.
        for f0 in [0.04f32, 0.3, 0.8] {
            for thickness in [0.0f32, 250.0, 600.0] {
                let f = film_fresnel(1.0, thickness, Rgb::splat(f0), 1.0);
                assert!((f - Rgb::splat(f0)).abs().max_element() < 0.02, "F0 {f0}, {thickness} nm: {f}");
            }
        }
    }

    #[test]
    fn without_strength_the_film_leaves_the_gltf_model() {
        use crate::rng::SequentialRng;
        use crate::sampling::uniform_sphere;
        let mut rng = SequentialRng::new(4);
        for (m, r, s) in [(0.0f32, 0.5f32, 1.0f32), (0.6, 0.3, 0.7), (1.0, 0.8, 1.0), (0.2, 0.0, 1.0)] {
            let base = MetallicRoughness::new(Rgb::new(0.8, 0.5, 0.3), m, r, s, Rgb::new(1.0, 0.9, 0.8), 1.5);
            let film = Iridescent::new(base, 0.0, 1.3, 400.0);
            for _ in 0..500 {
                let wo = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
                let wi = uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
                let (a, b) = (film.eval(wo, wi, TransportMode::Radiance), base.eval(wo, wi, TransportMode::Radiance));
                assert!((a - b).abs().max_element() <= 1e-5 * b.max_element().max(1e-3), "m {m} r {r} s {s} wo {wo} wi {wi}: {a} vs {b}");
                let (pa, pb) = (film.pdf(wo, wi, TransportMode::Radiance), base.pdf(wo, wi, TransportMode::Radiance));
                assert!((pa - pb).abs() <= 1e-5 * pb.max(1e-3), "{pa} vs {pb}");
            }
        }
        // With strength the colour changes with the thickness (what the extension is for).
        let base = MetallicRoughness::new(Rgb::ONE, 0.0, 0.4, 1.0, Rgb::ONE, 1.5);
        let f = |t: f32| Iridescent::new(base, 1.0, 1.3, t).coefficients(0.9).1;
        let (thin, thick) = (f(250.0), f(450.0));
        assert!((thin.x / thin.y - thick.x / thick.y).abs() > 0.3, "the hue hardly moves: {thin} vs {thick}");
    }
}
