//! Choosing a light by its power at the sample's time. A light that is switched off, hidden
//! (KHR_node_visibility), dimmed or shrunk for part of the animation would waste the samples
//! given to it by its peak power then, and one that grows from nothing (scaled up from zero)
//! would never be chosen if weighed as it is at the start. So the animation is cut into time
//! bins at the moments a light's emission or size can change, and each bin weighs every light
//! by a bound of what it emits during the bin.
//!
//! A weight must be positive wherever the light emits (light tracing and delta lights have no
//! other way to reach it), so the bins use upper bounds of the emission (`KeyedColor::bound`),
//! never samples of it, and a bin gets weight zero only where the light is dark all the time.
//! An emitter's area, which has no closed-form bound under rotations and non-uniform scales
//! (or a deformation), is sampled densely between its keys (`SampledArea`); a bin takes the
//! largest of the samples in it and on either side of it.

use crate::animation::KeyedColor;
use crate::math::luminance;
use crate::sampling::Distribution1D;

/// At most this many time bins, and at most `MAX_ENTRIES` weights over all bins together.
const MAX_BINS: usize = 256;
const MAX_ENTRIES: usize = 1 << 20;

/// One selection table per time bin.
#[derive(Clone, Debug)]
pub struct LightSelection {
    /// The start of every bin but the first (key-clock seconds, compared in f32 as key times
    /// are); the first bin starts at −∞ and the last ends at +∞.
    starts: Vec<f32>,
    tables: Vec<Distribution1D>,
}

impl Default for LightSelection {
    /// No lights: one empty table.
    fn default() -> Self {
        LightSelection { starts: Vec::new(), tables: vec![Distribution1D::default()] }
    }
}

/// What a light is weighed by: its power at its peak emission and size, and, where they
/// change over time, what scales that power down bin by bin.
#[derive(Clone, Copy, Debug)]
pub struct Weighing<'a> {
    pub power: f32,
    pub emission: Option<&'a KeyedColor>,
    pub area: Option<&'a SampledArea>,
}

impl Weighing<'_> {
    /// The share of the peak power the light can reach in [a, b]; exactly 1 for a light that
    /// never changes.
    fn share(&self, a: f32, b: f32) -> f32 {
        let emission = self.emission.map_or(1.0, |k| {
            let peak = luminance(k.peak());
            if peak > 0.0 {
                luminance(k.bound(a, b)) / peak
            } else {
                1.0
            }
        });
        let area = self.area.map_or(1.0, |s| if s.peak() > 0.0 { s.bound(a, b) / s.peak() } else { 1.0 });
        emission * area
    }
}

impl LightSelection {
    /// Bin by bin, light i gets `lights[i].power` times the share of its peak it can reach.
    pub fn over_time(lights: &[Weighing]) -> Self {
        // Without change times there is one bin, which still weighs a light that is never
        // shown (a frozen scene's hidden lights) by nothing.
        let changes = lights.iter().flat_map(|l| l.emission.into_iter().flat_map(|k| k.change_times()).chain(l.area.into_iter().flat_map(|s| s.keys.iter().copied())));
        let continuous = lights.iter().any(|l| l.emission.is_some_and(|k| !k.is_stepwise()) || l.area.is_some());
        let starts = bin_starts(changes.collect(), continuous, lights.len());
        let bin_ends = starts.iter().copied().chain([f32::INFINITY]);
        let tables = std::iter::once(f32::NEG_INFINITY)
            .chain(starts.iter().copied())
            .zip(bin_ends)
            .map(|(a, b)| Distribution1D::new(lights.iter().map(|l| l.power * l.share(a, b)).collect()))
            .collect();
        LightSelection { starts, tables }
    }

    /// The table for `time`.
    #[inline]
    pub fn at(&self, time: f64) -> &Distribution1D {
        if self.starts.is_empty() {
            return &self.tables[0];
        }
        let t = time as f32;
        &self.tables[self.starts.partition_point(|&s| s <= t)]
    }

    /// A light chosen at `time` with `u` and its probability; `None` when no light shines then.
    #[inline]
    pub fn choose(&self, time: f64, u: f32) -> Option<(usize, f32)> {
        let table = self.at(time);
        if table.is_empty() {
            return None;
        }
        let (i, pmf, _) = table.sample(u);
        Some((i, pmf))
    }

    /// How many time bins there are (1 when every light's emission is fixed).
    pub fn bins(&self) -> usize {
        self.tables.len()
    }
}

/// An emitter's world area over time, sampled between the keys of what moves or deforms it.
#[derive(Clone, Debug)]
pub struct SampledArea {
    /// The key times (where bins start).
    keys: Vec<f32>,
    /// Sample times (increasing, the keys among them) and the area at each.
    times: Vec<f32>,
    areas: Vec<f32>,
    peak: f32,
}

/// At most this many evaluations of a triangle's area per light (sample times × triangles),
/// and at most this many samples between two keys.
const AREA_EVALUATIONS: usize = 1 << 22;
const SAMPLES_PER_KEY: usize = 16;

impl SampledArea {
    /// `area(t)` sampled between `keys` (sorted) for an emitter of `triangles` triangles;
    /// `None` when it does not change (a rigid motion) or there are no two keys. Outside the
    /// keys the area is that at the nearest one, as glTF holds animations there.
    pub fn new(mut keys: Vec<f32>, triangles: usize, area: impl Fn(f64) -> f32) -> Option<SampledArea> {
        keys.retain(|t| t.is_finite());
        keys.dedup();
        let most_keys = (AREA_EVALUATIONS / triangles.max(1)).max(2);
        if keys.len() > most_keys {
            keys = (0..most_keys).map(|k| keys[k * (keys.len() - 1) / (most_keys - 1)]).collect();
        }
        if keys.len() < 2 {
            return None;
        }
        let per_key = (AREA_EVALUATIONS / (triangles.max(1) * keys.len())).clamp(1, SAMPLES_PER_KEY);
        let mut times: Vec<f32> = keys.windows(2).flat_map(|w| (0..per_key).map(move |k| w[0] + (w[1] - w[0]) * (k as f32 / per_key as f32))).collect();
        times.push(*keys.last().unwrap());
        times.dedup();
        let areas: Vec<f32> = times.iter().map(|&t| area(t as f64).max(0.0)).collect();
        let peak = areas.iter().copied().fold(0.0, f32::max);
        let least = areas.iter().copied().fold(f32::INFINITY, f32::min);
        if peak - least <= 1e-5 * peak {
            return None;
        }
        Some(SampledArea { keys, times, areas, peak })
    }

    /// The largest area sampled.
    pub fn peak(&self) -> f32 {
        self.peak
    }

    /// The largest sample in the bin [a, b) and of the two on either side of it: the area
    /// between two samples is taken to lie below the larger of them.
    pub fn bound(&self, a: f32, b: f32) -> f32 {
        let first = self.times.partition_point(|&t| t <= a).saturating_sub(1);
        let last = self.times.partition_point(|&t| t < b).min(self.times.len() - 1);
        self.areas[first..=last.max(first)].iter().copied().fold(0.0, f32::max)
    }
}

/// Where the bins start: every moment a light's emission or size can change, coarsened to the
/// bin limit, and the intervals between them split evenly (by length) where some emission
/// or size changes continuously, so that a fade gets weights that follow it.
fn bin_starts(mut times: Vec<f32>, continuous: bool, lights: usize) -> Vec<f32> {
    times.retain(|t| t.is_finite());
    times.sort_by(f32::total_cmp);
    times.dedup();
    let max_bins = (MAX_ENTRIES / lights.max(1)).clamp(1, MAX_BINS);
    if times.len() + 1 > max_bins {
        // Every so many of them, evenly by index.
        times = (0..max_bins - 1).map(|k| times[k * times.len() / (max_bins - 1)]).collect();
    }
    let spare = (max_bins - 1).saturating_sub(times.len());
    let span = match (times.first(), times.last()) {
        (Some(&first), Some(&last)) if continuous && spare > 0 && last > first => last - first,
        _ => return times,
    };
    let mut starts = Vec::with_capacity(max_bins - 1);
    for pair in times.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let pieces = ((b - a) / span * spare as f32).floor() as usize + 1;
        starts.extend((0..pieces).map(|k| a + (b - a) * (k as f32 / pieces as f32)));
    }
    starts.push(*times.last().unwrap());
    // Rounding can make neighbouring starts equal; a bin of no length is never looked up.
    starts.dedup();
    starts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::animation::{Interpolation, Track, Visibility};
    use crate::math::Rgb;
    use crate::rng::SequentialRng;

    /// Lights of `powers` whose emission changes as `emissions` say.
    fn select(powers: &[f32], emissions: &[Option<&KeyedColor>]) -> LightSelection {
        let lights: Vec<Weighing> = powers.iter().zip(emissions).map(|(&power, &emission)| Weighing { power, emission, area: None }).collect();
        LightSelection::over_time(&lights)
    }

    fn hidden_from_one_second() -> KeyedColor {
        KeyedColor { shown: Some(Visibility::from_keys(&[0.0, 1.0], &[true, false])), ..KeyedColor::constant(Rgb::ONE) }
    }

    #[test]
    fn lights_that_never_change_share_one_table() {
        let s = select(&[1.0, 3.0], &[None, None]);
        assert_eq!(s.bins(), 1);
        assert_eq!((s.at(-5.0).pmf(0), s.at(7.0).pmf(1)), (0.25, 0.75));
    }

    #[test]
    fn a_hidden_light_is_never_chosen_and_the_others_share_its_samples() {
        let blink = hidden_from_one_second();
        let s = select(&[1.0, 3.0], &[None, Some(&blink)]);
        assert_eq!(s.bins(), 2, "steps need no bins between them");
        assert_eq!((s.at(0.5).pmf(0), s.at(0.5).pmf(1)), (0.25, 0.75));
        assert_eq!((s.at(1.0).pmf(0), s.at(1.0).pmf(1)), (1.0, 0.0));
        let gone = select(&[2.0], &[Some(&blink)]);
        assert!(gone.at(2.0).is_empty() && !gone.at(0.0).is_empty());
        let never = KeyedColor { shown: Some(Visibility::constant(false)), ..KeyedColor::constant(Rgb::ONE) };
        let s = select(&[1.0, 3.0], &[None, Some(&never)]);
        assert_eq!((s.bins(), s.at(0.0).pmf(0)), (1, 1.0), "a light never shown gets nothing");
    }

    #[test]
    fn every_light_has_a_weight_wherever_it_shines() {
        // Random keyed lights (step, linear and cubic colours and scales, some blinking): at
        // random times, each light's weight is at least its power times the share of its peak
        // that it emits then, so nothing that shines is left unsampled.
        let mut rng = SequentialRng::new(5);
        let track = |interpolation: Interpolation, rng: &mut SequentialRng| {
            let times: Vec<f32> = (0..4).map(|k| k as f32 * 0.3 + 0.2 * rng.next_f32()).collect();
            let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
            Track { interpolation, times, values: (0..4 * per_key).map(|_| 3.0 * rng.next_f32() - 1.0).collect() }
        };
        let mut lights = Vec::new();
        for (k, interpolation) in [Interpolation::Step, Interpolation::Linear, Interpolation::CubicSpline].into_iter().cycle().take(9).enumerate() {
            let scale = track(interpolation, &mut rng);
            let shown = (k % 2 == 0).then(|| Visibility::from_keys(&[0.1, 0.4 + rng.next_f32()], &[true, false]));
            lights.push(KeyedColor { scale_keys: Some(scale), shown, ..KeyedColor::constant(Rgb::new(1.0, rng.next_f32(), 0.2)) });
        }
        let powers: Vec<f32> = (0..lights.len()).map(|k| 1.0 + k as f32).collect();
        let keys: Vec<Option<&KeyedColor>> = lights.iter().map(Some).collect();
        let s = select(&powers, &keys);
        assert!(s.bins() > 100, "continuous keys fill the bins: {}", s.bins());
        for _ in 0..20_000 {
            let t = 1.6 * rng.next_f64() - 0.2;
            let table = s.at(t);
            for (i, light) in lights.iter().enumerate() {
                let emitted = luminance(light.at(t)) / luminance(light.peak());
                assert!(table.weights[i] >= powers[i] * emitted * (1.0 - 1e-5), "light {i} at {t} s: weight {} for an emission share {emitted}", table.weights[i]);
            }
        }
    }

    #[test]
    fn the_bins_stay_within_their_limits() {
        let many_keys = Track { interpolation: Interpolation::Step, times: (0..10_000).map(|k| k as f32 * 0.01).collect(), values: vec![1.0; 10_000] };
        let light = KeyedColor { scale_keys: Some(many_keys), ..KeyedColor::constant(Rgb::ONE) };
        let s = select(&[1.0; 8], &[Some(&light); 8]);
        assert_eq!(s.bins(), MAX_BINS, "coarsened evenly");
        assert!(s.starts.windows(2).all(|w| w[0] < w[1]));
        let fade = Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![1.0, 0.0] };
        let fading = KeyedColor { scale_keys: Some(fade), ..KeyedColor::constant(Rgb::ONE) };
        let crowd = 100_000;
        let s = select(&vec![1.0; crowd], &vec![Some(&fading); crowd]);
        assert!(s.bins() * crowd <= MAX_ENTRIES && s.bins() > 1, "{} bins", s.bins());
    }

    #[test]
    fn a_light_that_grows_from_nothing_is_weighed_by_its_size_then() {
        // Scaled from 0 to 1 over a second (area ∝ t²), then shrunk back by 2 s; a rigid
        // motion (a turn) keeps its area and needs no samples.
        let area = |t: f64| {
            let s = if t < 1.0 { t.max(0.0) } else { (2.0 - t).max(0.0) };
            (s * s) as f32
        };
        let grown = SampledArea::new(vec![0.0, 1.0, 2.0], 12, area).unwrap();
        assert_eq!(grown.peak(), 1.0);
        assert!(SampledArea::new(vec![0.0, 1.0], 12, |_| 3.0).is_none());
        assert!(SampledArea::new(vec![0.5], 12, area).is_none(), "one key: nothing changes");
        let s = LightSelection::over_time(&[Weighing { power: 1.0, emission: None, area: None }, Weighing { power: 1.0, emission: None, area: Some(&grown) }]);
        assert!(s.bins() > 100, "{} bins", s.bins());
        let mut rng = SequentialRng::new(9);
        for _ in 0..10_000 {
            let t = 2.4 * rng.next_f64() - 0.2;
            let weight = s.at(t).weights[1];
            // The weight is at least the area at the samples around t, so at least the area at
            // t, and not more than the area it reaches within two samples (1/8 s) of t.
            assert!(weight >= area(t) * (1.0 - 1e-5), "at {t} s: weight {weight} for an area {}", area(t));
            assert!(weight <= area(t) + 2.0 / 8.0, "at {t} s: weight {weight}, far above the area {}", area(t));
        }
        assert_eq!(s.at(-1.0).weights[1], 0.0, "before it grows it has no size");
    }
}
