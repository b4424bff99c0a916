//! Lights and light selection. Area lights are emissive mesh instances; point and spot lights are
//! delta positions, directional lights a delta direction; the environment is every direction.
//!
//! Densities are kept in area measure (selection probability × 1/area at the query's time) and
//! converted to solid angle in one place, [`area_to_solid_angle`].

pub mod area;
pub mod emission;
pub mod environment;
pub mod punctual;
pub mod selection;

use crate::animation::KeyedColor;
use crate::geometry::{Accel, GeometricPoint, WorldTriangle};
use crate::math::{luminance, Rgb, Vec2, Vec3};
use area::{AreaLight, AreaPoint};
use environment::Environment;
use punctual::{DirectionalLight, PunctualLight};
use selection::{LightSelection, Weighing};

/// Converts an area density at a light point to a solid-angle density seen from a point at
/// distance `dist` (|cos θ| at the light).
#[inline]
pub fn area_to_solid_angle(pdf_area: f32, dist: f32, abs_cos_light: f32) -> f32 {
    let pdf = pdf_area * dist * dist / abs_cos_light;
    if abs_cos_light <= 0.0 {
        0.0
    } else {
        pdf
    }
}

#[derive(Clone, Debug)]
pub enum Light {
    Area(AreaLight),
    Punctual(PunctualLight),
    Directional(DirectionalLight),
    Environment,
}

impl Light {
    /// What makes the light's emission change over time, if anything does.
    pub fn emission_keys(&self) -> Option<&KeyedColor> {
        match self {
            Light::Area(a) => a.keys.as_deref(),
            Light::Punctual(l) => l.keys.as_ref().map(|k| &k.intensity),
            Light::Directional(l) => l.keys.as_ref().map(|k| &k.intensity),
            Light::Environment => None,
        }
    }
}

/// A point chosen on a light for next-event estimation from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Emitted radiance (or intensity / dist² for delta lights) arriving at the reference point.
    pub radiance: Rgb,
    /// Unit direction from the reference point to the light.
    pub wi: Vec3,
    pub dist: f32,
    /// Solid-angle density at the reference point, including light selection; for delta lights
    /// the selection probability alone. The estimate is `f · radiance · |cos| / pdf`.
    pub pdf: f32,
    pub delta: bool,
    /// The light surface point, for the shadow ray's far-end offset.
    pub surface: Option<GeometricPoint>,
    /// The world position for point and spot lights, far away for directions (the environment
    /// and directional lights, whose `dist` is not the distance to it).
    pub p: Vec3,
    pub light: u32,
}

/// What `LightSampler::choose` found.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Chosen<'a> {
    Nothing,
    /// A point at barycentrics (b1, b2) of a world triangle of an untextured area light that
    /// never moves, to be posed there (`WorldTriangle`'s `point` and `face`) and given area
    /// density `tri_pmf` / area, on a light picked with probability `pmf`.
    OnTriangle { triangle: &'a WorldTriangle, b1: f32, b2: f32, tri_pmf: f32, pmf: f32, radiance: Rgb, two_sided: bool },
    /// A point on an area light picked with selection probability `pmf`.
    Area { point: AreaPoint, pmf: f32 },
    /// A whole sample of another light.
    Whole(LightSample),
}

#[derive(Clone, Debug, Default)]
pub struct LightSampler {
    pub lights: Vec<Light>,
    selection: LightSelection,
    /// For each instance, the area light that owns it.
    area_of_instance: Vec<Option<u32>>,
    environment_index: Option<u32>,
}

impl LightSampler {
    /// `powers` are the selection weights (approximate emitted power, at its peak emission and
    /// size for a light whose emission or area is animated), parallel to `lights`. A light
    /// whose emission or area changes over time is weighed, time bin by time bin, by the share
    /// of that peak it can reach then.
    pub fn new(lights: Vec<Light>, powers: Vec<f32>, instance_count: usize) -> Self {
        let mut area_of_instance = vec![None; instance_count];
        let mut environment_index = None;
        for (i, l) in lights.iter().enumerate() {
            match l {
                Light::Area(a) => area_of_instance[a.instance as usize] = Some(i as u32),
                Light::Environment => environment_index = Some(i as u32),
                _ => {}
            }
        }
        let weighings: Vec<Weighing> = lights
            .iter()
            .zip(powers)
            .map(|(l, power)| Weighing { power, emission: l.emission_keys(), area: if let Light::Area(a) = l { a.size.as_deref() } else { None } })
            .collect();
        let selection = LightSelection::over_time(&weighings);
        LightSampler { lights, selection, area_of_instance, environment_index }
    }

    /// How many time bins light selection uses (1 when no light's emission changes).
    pub fn selection_bins(&self) -> usize {
        self.selection.bins()
    }

    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// The probability of choosing `light` at `time`.
    pub fn selection_pmf(&self, light: u32, time: f64) -> f32 {
        self.selection.at(time).pmf(light as usize)
    }

    pub fn area_light_of(&self, instance: u32) -> Option<u32> {
        self.area_of_instance.get(instance as usize).copied().flatten()
    }

    /// Samples a light point for NEE from `p` at time `time`.
    #[inline]
    pub fn sample(
        &self,
        accel: &Accel,
        textures: &[crate::material::Texture],
        env: Option<&Environment>,
        p: Vec3,
        time: f64,
        u_select: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        let (i, pmf) = self.selection.choose(time, u_select)?;
        let mut s = match &self.lights[i] {
            Light::Area(a) => a.sample(accel, textures, p, time, u)?,
            Light::Punctual(l) => l.sample(p, time)?,
            Light::Directional(l) => l.sample(p, time)?,
            Light::Environment => env?.sample(p, u)?,
        };
        s.light = i as u32;
        // Delta lights carry the discrete selection probability as their "pdf".
        s.pdf = if s.delta { pmf } else { s.pdf * pmf };
        Some(s)
    }

    /// `sample` in two halves for area lights, so that many vertices can do the second half
    /// together: the light and its point are chosen here (for a static, untextured light only
    /// the triangle and barycentrics, which the caller poses), and the caller sees the point
    /// from `p` with `area::seen_from` (the pdf times `pmf`). Other lights are sampled whole.
    #[inline]
    pub(crate) fn choose<'a>(
        &self,
        accel: &'a Accel,
        textures: &[crate::material::Texture],
        env: Option<&Environment>,
        p: Vec3,
        time: f64,
        u_select: f32,
        u: Vec2,
    ) -> Chosen<'a> {
        let Some((i, pmf)) = self.selection.choose(time, u_select) else { return Chosen::Nothing };
        if let Light::Area(a) = &self.lights[i] {
            // An untextured, unmasked light that never moves and whose emission is not
            // animated: its point is left to pose on the triangle.
            if let (None, None, None, Some(triangles)) = (a.texture, a.mask, &a.keys, accel.world_triangles(a.instance as usize)) {
                return a.choose_triangle(u).map_or(Chosen::Nothing, |(tri, tri_pmf, b1, b2)| Chosen::OnTriangle {
                    triangle: &triangles[tri as usize],
                    b1,
                    b2,
                    tri_pmf,
                    pmf,
                    radiance: a.radiance,
                    two_sided: a.two_sided,
                });
            }
            return a.choose(accel, textures, time, u).map_or(Chosen::Nothing, |point| Chosen::Area { point, pmf });
        }
        self.sample(accel, textures, env, p, time, u_select, u).map_or(Chosen::Nothing, Chosen::Whole)
    }

    /// The light that the environment is, if the scene has one.
    pub fn environment_light(&self) -> Option<u32> {
        self.environment_index
    }

    /// Area density, light selection included, with which `sample` picks the emitter point
    /// `light_point` at `time` (from anywhere: points are chosen by area).
    pub fn pdf_light_point(&self, accel: &Accel, light_point: &GeometricPoint, time: f64) -> f32 {
        let Some(li) = self.area_light_of(light_point.instance) else { return 0.0 };
        let Light::Area(a) = &self.lights[li as usize] else { return 0.0 };
        self.selection_pmf(li, time) * a.pdf_area(accel, light_point)
    }

    /// Solid-angle density with which `sample` picks the emitter point `light_point` seen from
    /// `p` at `time`.
    pub fn pdf_area_hit(&self, accel: &Accel, p: Vec3, light_point: &GeometricPoint, time: f64) -> f32 {
        let pdf_area = self.pdf_light_point(accel, light_point, time);
        if pdf_area == 0.0 {
            return 0.0;
        }
        let d = light_point.p - p;
        let dist = d.length();
        area_to_solid_angle(pdf_area, dist, (d / dist).dot(light_point.ng).abs())
    }

    /// Solid-angle density with which `sample` picks the environment direction `dir` at `time`.
    pub fn pdf_environment(&self, env: &Environment, dir: Vec3, time: f64) -> f32 {
        match self.environment_index {
            Some(i) => self.selection_pmf(i, time) * env.pdf(dir),
            None => 0.0,
        }
    }

    /// Weight for choosing a light by power; a convenience for scene building.
    pub fn power_of(radiance: Rgb, scale: f32) -> f32 {
        luminance(radiance).max(0.0) * scale
    }
}

#[cfg(test)]
mod tests;
