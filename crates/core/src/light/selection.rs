//! Choosing a light by its power at the sample's time. A light that is switched off, hidden
//! (KHR_node_visibility) or dimmed for part of the animation would waste the samples given to it
//! by its peak power then; the animation is cut into time bins at the moments emission can
//! change, and each bin weighs every light by a bound of what it emits during the bin.
//!
//! A weight must be positive wherever the light emits (light tracing and delta lights have no
//! other way to reach it), so the bins use upper bounds (`KeyedColor::bound`), never samples of
//! the emission; a bin gets weight zero only where the light is dark all the time.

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

impl LightSelection {
    /// `powers[i]` weighs light i at its peak emission; `emissions[i]`, where the emission
    /// changes over time, scales that weight bin by bin by the share of its peak the light can
    /// reach in the bin.
    pub fn over_time(powers: Vec<f32>, emissions: &[Option<&KeyedColor>]) -> Self {
        debug_assert_eq!(powers.len(), emissions.len());
        // Without change times there is one bin, which still weighs a light that is never
        // shown (a frozen scene's hidden lights) by nothing.
        let starts = bin_starts(emissions.iter().flatten().copied(), powers.len());
        let peaks: Vec<f32> = emissions.iter().map(|e| e.map_or(0.0, |k| luminance(k.peak()))).collect();
        let bin_ends = starts.iter().copied().chain([f32::INFINITY]);
        let tables = std::iter::once(f32::NEG_INFINITY)
            .chain(starts.iter().copied())
            .zip(bin_ends)
            .map(|(a, b)| {
                let weights = powers.iter().zip(emissions).zip(&peaks).map(|((&power, emission), &peak)| match emission {
                    Some(k) if peak > 0.0 => power * (luminance(k.bound(a, b)) / peak),
                    _ => power,
                });
                Distribution1D::new(weights.collect())
            })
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

/// Where the bins start: every moment a light's emission can change, coarsened to the bin
/// limit, and the intervals between them split evenly (by length) where some emission
/// changes continuously, so that a fade gets weights that follow it.
fn bin_starts<'a>(emissions: impl Iterator<Item = &'a KeyedColor> + Clone, lights: usize) -> Vec<f32> {
    let mut times: Vec<f32> = emissions.clone().flat_map(|k| k.change_times()).filter(|t| t.is_finite()).collect();
    times.sort_by(f32::total_cmp);
    times.dedup();
    let max_bins = (MAX_ENTRIES / lights.max(1)).clamp(1, MAX_BINS);
    if times.len() + 1 > max_bins {
        // Every so many of them, evenly by index.
        times = (0..max_bins - 1).map(|k| times[k * times.len() / (max_bins - 1)]).collect();
    }
    let continuous = emissions.clone().any(|k| !k.is_stepwise());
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

    fn hidden_from_one_second() -> KeyedColor {
        KeyedColor { shown: Some(Visibility::from_keys(&[0.0, 1.0], &[true, false])), ..KeyedColor::constant(Rgb::ONE) }
    }

    #[test]
    fn lights_that_never_change_share_one_table() {
        let s = LightSelection::over_time(vec![1.0, 3.0], &[None, None]);
        assert_eq!(s.bins(), 1);
        assert_eq!((s.at(-5.0).pmf(0), s.at(7.0).pmf(1)), (0.25, 0.75));
    }

    #[test]
    fn a_hidden_light_is_never_chosen_and_the_others_share_its_samples() {
        let blink = hidden_from_one_second();
        let s = LightSelection::over_time(vec![1.0, 3.0], &[None, Some(&blink)]);
        assert_eq!(s.bins(), 2, "steps need no bins between them");
        assert_eq!((s.at(0.5).pmf(0), s.at(0.5).pmf(1)), (0.25, 0.75));
        assert_eq!((s.at(1.0).pmf(0), s.at(1.0).pmf(1)), (1.0, 0.0));
        let gone = LightSelection::over_time(vec![2.0], &[Some(&blink)]);
        assert!(gone.at(2.0).is_empty() && !gone.at(0.0).is_empty());
        let never = KeyedColor { shown: Some(Visibility::constant(false)), ..KeyedColor::constant(Rgb::ONE) };
        let s = LightSelection::over_time(vec![1.0, 3.0], &[None, Some(&never)]);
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
        let s = LightSelection::over_time(powers.clone(), &keys);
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
        let s = LightSelection::over_time(vec![1.0; 8], &[Some(&light); 8]);
        assert_eq!(s.bins(), MAX_BINS, "coarsened evenly");
        assert!(s.starts.windows(2).all(|w| w[0] < w[1]));
        let fade = Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![1.0, 0.0] };
        let fading = KeyedColor { scale_keys: Some(fade), ..KeyedColor::constant(Rgb::ONE) };
        let crowd = 100_000;
        let s = LightSelection::over_time(vec![1.0; crowd], &vec![Some(&fading); crowd]);
        assert!(s.bins() * crowd <= MAX_ENTRIES && s.bins() > 1, "{} bins", s.bins());
    }
}
