//! Key-framed animation: glTF-style TRS channels per node, composed along the node chain (and
//! scalar tracks for morph target weights, which `geometry::deform` applies).
//!
//! Translation, rotation and scale are interpolated per node and then composed, never matrices
//! (glTF spec, Appendix C). Rotations take the shortest arc and are renormalised; CUBICSPLINE
//! tangents are scaled by the key interval; times outside the keys clamp to the end values.

use std::ops::{Add, Mul};

use crate::math::{Aabb, Affine3A, Quat, Rgb, Vec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Step,
    Linear,
    CubicSpline,
}

/// Values a track can hold.
pub trait Keyable: Copy {
    fn lerp_key(a: Self, b: Self, s: f32) -> Self;
    fn hermite(p0: Self, m0: Self, p1: Self, m1: Self, s: f32, dt: f32) -> Self;
    /// Whether it is zero in every component (a tangent that holds a spline's value).
    fn is_zero(self) -> bool;
    fn finish(self) -> Self {
        self
    }
}

impl Keyable for Vec3 {
    fn lerp_key(a: Self, b: Self, s: f32) -> Self {
        a.lerp(b, s)
    }
    fn is_zero(self) -> bool {
        self == Vec3::ZERO
    }
    fn hermite(p0: Self, m0: Self, p1: Self, m1: Self, s: f32, dt: f32) -> Self {
        hermite_sum(p0, m0, p1, m1, s, dt)
    }
}

impl Keyable for f32 {
    fn lerp_key(a: Self, b: Self, s: f32) -> Self {
        a + (b - a) * s
    }
    fn is_zero(self) -> bool {
        self == 0.0
    }
    fn hermite(p0: Self, m0: Self, p1: Self, m1: Self, s: f32, dt: f32) -> Self {
        hermite_sum(p0, m0, p1, m1, s, dt)
    }
}

/// Values whose magnitude can be bounded over an interval of a track (colours and scalars).
pub trait Bounded: Keyable + Mul<f32, Output = Self> + Add<Output = Self> {
    fn magnitude(self) -> Self;
    fn larger(self, other: Self) -> Self;
}

impl Bounded for Vec3 {
    fn magnitude(self) -> Self {
        self.abs()
    }
    fn larger(self, other: Self) -> Self {
        self.max(other)
    }
}

impl Bounded for f32 {
    fn magnitude(self) -> Self {
        self.abs()
    }
    fn larger(self, other: Self) -> Self {
        self.max(other)
    }
}

impl Keyable for Quat {
    fn lerp_key(a: Self, b: Self, s: f32) -> Self {
        slerp_shortest(a, b, s)
    }
    fn is_zero(self) -> bool {
        glam::Vec4::from(self) == glam::Vec4::ZERO
    }
    fn hermite(p0: Self, m0: Self, p1: Self, m1: Self, s: f32, dt: f32) -> Self {
        let [p0, m0, p1, m1] = [p0, m0, p1, m1].map(glam::Vec4::from);
        Quat::from_vec4(hermite_sum(p0, m0, p1, m1, s, dt))
    }
    fn finish(self) -> Self {
        let l = self.length();
        if l > 0.0 && l.is_finite() {
            self / l
        } else {
            Quat::IDENTITY
        }
    }
}

/// The cubic Hermite spline through p0 and p1 with tangents m0 and m1 (per second, hence the
/// key interval dt) at s in [0, 1] (glTF spec, Appendix C).
fn hermite_sum<T: Copy + Mul<f32, Output = T> + Add<Output = T>>(p0: T, m0: T, p1: T, m1: T, s: f32, dt: f32) -> T {
    let s2 = s * s;
    let s3 = s2 * s;
    let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
    p0 * h00 + m0 * (h10 * dt) + p1 * h01 + m1 * (h11 * dt)
}

/// Spherical linear interpolation along the shorter of the two arcs.
pub fn slerp_shortest(a: Quat, b: Quat, s: f32) -> Quat {
    let mut d = a.dot(b);
    let b = if d < 0.0 {
        d = -d;
        -b
    } else {
        b
    };
    if d > 0.9995 {
        return Quat::from_vec4(glam::Vec4::from(a).lerp(glam::Vec4::from(b), s)).normalize();
    }
    let theta = d.clamp(-1.0, 1.0).acos();
    let sin_t = theta.sin();
    let wa = ((1.0 - s) * theta).sin() / sin_t;
    let wb = (s * theta).sin() / sin_t;
    Quat::from_vec4(glam::Vec4::from(a) * wa + glam::Vec4::from(b) * wb).normalize()
}

/// One animated property: key times with values (and tangents for CUBICSPLINE).
#[derive(Clone, Debug)]
pub struct Track<T: Keyable> {
    pub interpolation: Interpolation,
    pub times: Vec<f32>,
    /// For STEP/LINEAR one value per key; for CUBICSPLINE three per key (in-tangent, value, out-tangent).
    pub values: Vec<T>,
}

impl<T: Keyable> Track<T> {
    fn value(&self, i: usize) -> T {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * i + 1],
            _ => self.values[i],
        }
    }

    pub fn sample(&self, t: f32) -> T {
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return self.value(0).finish();
        }
        if t >= self.times[n - 1] {
            return self.value(n - 1).finish();
        }
        // Last key with time <= t.
        let i = self.times.partition_point(|&k| k <= t) - 1;
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let dt = t1 - t0;
        let s = if dt > 0.0 { (t - t0) / dt } else { 0.0 };
        let v = match self.interpolation {
            Interpolation::Step => self.value(i),
            Interpolation::Linear => T::lerp_key(self.value(i), self.value(i + 1), s),
            Interpolation::CubicSpline => {
                let p0 = self.values[3 * i + 1];
                let m0 = self.values[3 * i + 2];
                let m1 = self.values[3 * (i + 1)];
                let p1 = self.values[3 * (i + 1) + 1];
                T::hermite(p0, m0, p1, m1, s, dt)
            }
        };
        v.finish()
    }

    pub fn time_range(&self) -> (f32, f32) {
        (self.times[0], *self.times.last().unwrap())
    }

    /// The key segments (segment i from key i to key i + 1) that an interval meets, given the
    /// keys inside it: from the one its start is in to the one its end is in.
    fn segments_meeting(&self, inside: std::ops::Range<usize>) -> std::ops::Range<usize> {
        inside.start.saturating_sub(1)..inside.end.min(self.times.len() - 1)
    }
}

impl<T: Keyable + PartialEq> Track<T> {
    /// Whether `sample` gives one value at every time in [a, b] (up to the rounding of
    /// interpolating between equal keys): the keys that take over inside repeat the value at
    /// a, and for a spline the tangents of the segments that meet [a, b] are zero.
    pub fn constant_over(&self, a: f32, b: f32) -> bool {
        let v = self.sample(a);
        let inside = self.times.partition_point(|&t| t <= a)..self.times.partition_point(|&t| t <= b);
        if !inside.clone().all(|i| self.value(i).finish() == v) {
            return false;
        }
        match self.interpolation {
            Interpolation::Step => true,
            Interpolation::Linear => self.sample(b) == v,
            Interpolation::CubicSpline => {
                self.sample(b) == v && self.segments_meeting(inside).all(|i| self.values[3 * i + 2].is_zero() && self.values[3 * (i + 1)].is_zero())
            }
        }
    }
}

impl<T: Bounded> Track<T> {
    /// An upper bound of the magnitude of `sample` at times in [a, b) (component by component;
    /// a may be −∞ and b +∞): the values at a and at the keys inside, the limit at b for the
    /// interpolations that are continuous, and for a cubic segment that meets the interval
    /// max(|p0|, |p1|) + 4/27 · dt · (|m0| + |m1|), since the Hermite basis functions of the
    /// values are non-negative and sum to one and those of the tangents never exceed 4/27.
    pub fn bound(&self, a: f32, b: f32) -> T {
        let mut m = self.sample(a).magnitude();
        let inside = self.times.partition_point(|&t| t <= a)..self.times.partition_point(|&t| t < b);
        for i in inside.clone() {
            m = m.larger(self.value(i).magnitude());
        }
        match self.interpolation {
            Interpolation::Step => {}
            Interpolation::Linear => {
                if b.is_finite() {
                    m = m.larger(self.sample(b).magnitude());
                }
            }
            Interpolation::CubicSpline => {
                for i in self.segments_meeting(inside) {
                    let dt = self.times[i + 1] - self.times[i];
                    let values = self.value(i).magnitude().larger(self.value(i + 1).magnitude());
                    let tangents = self.values[3 * i + 2].magnitude() + self.values[3 * (i + 1)].magnitude();
                    m = m.larger(values + tangents * (dt * 4.0 / 27.0));
                }
            }
        }
        m
    }
}

/// Whether something is there over time: KHR_node_visibility's `visible`, animated through
/// KHR_animation_pointer, of a node and of every node above it. A step function on the
/// animation clock like a STEP track: the value of the last key at or before t, the first
/// key's value before it. Kept as the value before the first change and the changes, so two
/// of them combine (`and`) into one of the same form.
#[derive(Clone, Debug, PartialEq)]
pub struct Visibility {
    initial: bool,
    /// (time, the value from then on), at increasing times, each value the other of the one
    /// before it.
    changes: Vec<(f32, bool)>,
}

impl Visibility {
    pub fn constant(shown: bool) -> Visibility {
        Visibility { initial: shown, changes: Vec::new() }
    }

    /// From STEP keys (times non-decreasing, as an importer checks; of two keys at one time
    /// the later takes over, as `Track::sample` lets it).
    pub fn from_keys(times: &[f32], shown: &[bool]) -> Visibility {
        let mut v = Visibility::constant(shown.first().copied().unwrap_or(true));
        for (&t, &s) in times.iter().zip(shown).skip(1) {
            v.switch(t, s);
        }
        v
    }

    /// Appends "from `t` on, `shown`" (t not before the last change).
    fn switch(&mut self, t: f32, shown: bool) {
        if self.changes.last().is_some_and(|c| c.0 == t) {
            self.changes.pop();
        }
        if shown != self.changes.last().map_or(self.initial, |c| c.1) {
            self.changes.push((t, shown));
        }
    }

    /// Whether it is there at `time` (seconds; compared in f32 as key times are).
    #[inline]
    pub fn at(&self, time: f64) -> bool {
        self.at_key_time(time as f32)
    }

    fn at_key_time(&self, t: f32) -> bool {
        match self.changes.partition_point(|c| c.0 <= t) {
            0 => self.initial,
            n => self.changes[n - 1].1,
        }
    }

    /// There exactly when both are.
    pub fn and(&self, other: &Visibility) -> Visibility {
        let mut times: Vec<f32> = self.changes.iter().chain(&other.changes).map(|c| c.0).collect();
        times.sort_by(f32::total_cmp);
        let mut v = Visibility::constant(self.initial && other.initial);
        for t in times {
            v.switch(t, self.at_key_time(t) && other.at_key_time(t));
        }
        v
    }

    /// The value, when it never changes.
    pub fn fixed(&self) -> Option<bool> {
        self.changes.is_empty().then_some(self.initial)
    }

    /// The times at which it changes.
    pub fn change_times(&self) -> impl Iterator<Item = f32> + '_ {
        self.changes.iter().map(|c| c.0)
    }

    /// Whether it does not change at any time in (a, b] (seconds).
    pub fn constant_over(&self, a: f64, b: f64) -> bool {
        let (a, b) = (a as f32, b as f32);
        !self.changes.iter().any(|c| a < c.0 && c.0 <= b)
    }

    /// Whether it is there at some time in [a, b) (seconds on the key clock).
    pub fn shown_during(&self, a: f32, b: f32) -> bool {
        self.at_key_time(a) || self.changes.iter().any(|&(t, shown)| shown && a < t && t < b)
    }
}

/// A colour times a scalar, either of which may be keyed: a light's colour × intensity, a
/// material's emissiveFactor × emissive strength (KHR_animation_pointer). The static values
/// stand in for the factor that is not keyed. What a light emits over time: an area light's
/// also carries its instance's visibility.
#[derive(Clone, Debug)]
pub struct KeyedColor {
    pub color: Rgb,
    pub scale: f32,
    pub color_keys: Option<Track<Vec3>>,
    pub scale_keys: Option<Track<f32>>,
    /// When the node that carries the light is hidden for a while (KHR_node_visibility): it
    /// gives nothing then.
    pub shown: Option<Visibility>,
}

impl KeyedColor {
    /// A colour that does not change (until keys or a visibility are set).
    pub fn constant(color: Rgb) -> KeyedColor {
        KeyedColor { color, scale: 1.0, color_keys: None, scale_keys: None, shown: None }
    }

    /// The product at `time`; a spline that overshoots below zero gives zero, not a negative
    /// colour. Out of line: the static values' path, inlined where lights are evaluated, stays
    /// small.
    #[inline(never)]
    pub fn at(&self, time: f64) -> Rgb {
        if self.shown.as_ref().is_some_and(|v| !v.at(time)) {
            return Rgb::ZERO;
        }
        let t = time as f32;
        let color = self.color_keys.as_ref().map_or(self.color, |k| k.sample(t));
        let scale = self.scale_keys.as_ref().map_or(self.scale, |k| k.sample(t));
        (color * scale).max(Rgb::ZERO)
    }

    /// An upper bound of `at` over all times, component by component: the largest magnitudes
    /// of the keys (tangents included, which bounds a spline between its keys only roughly),
    /// times those of the other factor. For light selection, which needs a weight that is
    /// positive wherever the light shines, not an exact one.
    #[inline(never)]
    pub fn peak(&self) -> Rgb {
        let color = self.color_keys.as_ref().map_or(self.color, |k| k.values.iter().fold(Rgb::ZERO, |m, v| m.max(v.abs())));
        let scale = self.scale_keys.as_ref().map_or(self.scale, |k| k.values.iter().fold(0.0f32, |m, v| m.max(v.abs())));
        color * scale
    }

    /// An upper bound of `at` at times in [a, b) (key-clock seconds, a may be −∞ and b +∞),
    /// component by component; zero where it is hidden all that time.
    pub fn bound(&self, a: f32, b: f32) -> Rgb {
        if self.shown.as_ref().is_some_and(|v| !v.shown_during(a, b)) {
            return Rgb::ZERO;
        }
        let color = self.color_keys.as_ref().map_or(self.color.abs(), |k| k.bound(a, b));
        let scale = self.scale_keys.as_ref().map_or(self.scale.abs(), |k| k.bound(a, b));
        color * scale
    }

    /// Whether `at` gives one value at every time in [a, b] (seconds).
    pub fn constant_over(&self, a: f64, b: f64) -> bool {
        let (ka, kb) = (a as f32, b as f32);
        self.shown.as_ref().is_none_or(|v| v.constant_over(a, b))
            && self.color_keys.as_ref().is_none_or(|k| k.constant_over(ka, kb))
            && self.scale_keys.as_ref().is_none_or(|k| k.constant_over(ka, kb))
    }

    /// The moments from which `at` can change: the keys' times and the visibility's changes.
    pub fn change_times(&self) -> Vec<f32> {
        let keys = self.color_keys.iter().flat_map(|k| &k.times).chain(self.scale_keys.iter().flat_map(|k| &k.times));
        keys.copied().chain(self.shown.iter().flat_map(|v| v.change_times())).collect()
    }

    /// Whether it changes only at its change times (every keyed factor is STEP).
    pub fn is_stepwise(&self) -> bool {
        self.color_keys.as_ref().is_none_or(|k| k.interpolation == Interpolation::Step) && self.scale_keys.as_ref().is_none_or(|k| k.interpolation == Interpolation::Step)
    }
}

/// A node's local transform: static TRS or matrix, with optional animated channels.
#[derive(Clone, Debug)]
pub struct NodeMotion {
    pub name: String,
    /// The rest-pose local transform, used as-is when no channel animates the node.
    pub rest: Affine3A,
    pub rest_trs: (Vec3, Quat, Vec3),
    pub translation: Option<Track<Vec3>>,
    pub rotation: Option<Track<Quat>>,
    pub scale: Option<Track<Vec3>>,
}

impl NodeMotion {
    pub fn fixed(name: impl Into<String>, m: Affine3A) -> Self {
        let (s, r, t) = m.to_scale_rotation_translation();
        NodeMotion { name: name.into(), rest: m, rest_trs: (t, r, s), translation: None, rotation: None, scale: None }
    }

    pub fn is_animated(&self) -> bool {
        self.translation.is_some() || self.rotation.is_some() || self.scale.is_some()
    }

    /// Whether its local transform is the same at every time in [a, b].
    pub fn constant_over(&self, a: f32, b: f32) -> bool {
        self.translation.as_ref().is_none_or(|k| k.constant_over(a, b))
            && self.rotation.as_ref().is_none_or(|k| k.constant_over(a, b))
            && self.scale.as_ref().is_none_or(|k| k.constant_over(a, b))
    }

    pub fn local(&self, t: f32) -> Affine3A {
        if !self.is_animated() {
            return self.rest;
        }
        let tr = self.translation.as_ref().map_or(self.rest_trs.0, |k| k.sample(t));
        let ro = self.rotation.as_ref().map_or(self.rest_trs.1, |k| k.sample(t));
        let sc = self.scale.as_ref().map_or(self.rest_trs.2, |k| k.sample(t));
        Affine3A::from_scale_rotation_translation(sc, ro, tr)
    }

    /// Every key time of this node's channels.
    pub fn key_times(&self) -> Vec<f32> {
        let mut v = Vec::new();
        if let Some(k) = &self.translation {
            v.extend_from_slice(&k.times);
        }
        if let Some(k) = &self.rotation {
            v.extend_from_slice(&k.times);
        }
        if let Some(k) = &self.scale {
            v.extend_from_slice(&k.times);
        }
        v
    }
}

/// Index into the scene's node table.
pub type NodeId = usize;

/// All nodes with their parent links; an object's world transform is the chain root→leaf.
#[derive(Clone, Debug, Default)]
pub struct NodeGraph {
    pub nodes: Vec<NodeMotion>,
    pub parent: Vec<Option<NodeId>>,
}

impl NodeGraph {
    pub fn add(&mut self, node: NodeMotion, parent: Option<NodeId>) -> NodeId {
        self.nodes.push(node);
        self.parent.push(parent);
        self.nodes.len() - 1
    }

    /// The chain of nodes from the root down to `leaf`.
    pub fn chain(&self, leaf: NodeId) -> Vec<NodeId> {
        let mut c = vec![leaf];
        let mut cur = leaf;
        while let Some(p) = self.parent[cur] {
            c.push(p);
            cur = p;
        }
        c.reverse();
        c
    }
}

/// A world transform as a function of time, ready to evaluate (a flattened node chain).
#[derive(Clone, Debug)]
pub struct Motion {
    /// Static prefix folded into one matrix, then the animated tail (root to leaf).
    segments: Vec<MotionSegment>,
    animated: bool,
    key_times: Vec<f32>,
}

#[derive(Clone, Debug)]
enum MotionSegment {
    Fixed(Affine3A),
    Animated(NodeMotion),
}

impl Motion {
    pub fn fixed(m: Affine3A) -> Self {
        Motion { segments: vec![MotionSegment::Fixed(m)], animated: false, key_times: Vec::new() }
    }

    /// Builds the motion of `leaf` in `graph`, optionally followed by a fixed local offset.
    pub fn from_graph(graph: &NodeGraph, leaf: NodeId) -> Self {
        let mut segments: Vec<MotionSegment> = Vec::new();
        let mut key_times = Vec::new();
        for id in graph.chain(leaf) {
            let n = &graph.nodes[id];
            if n.is_animated() {
                key_times.extend(n.key_times());
                segments.push(MotionSegment::Animated(n.clone()));
            } else {
                match segments.last_mut() {
                    Some(MotionSegment::Fixed(m)) => *m = *m * n.rest,
                    _ => segments.push(MotionSegment::Fixed(n.rest)),
                }
            }
        }
        if segments.is_empty() {
            segments.push(MotionSegment::Fixed(Affine3A::IDENTITY));
        }
        key_times.sort_by(|a, b| a.partial_cmp(b).unwrap());
        key_times.dedup();
        let animated = segments.iter().any(|s| matches!(s, MotionSegment::Animated(_)));
        Motion { segments, animated, key_times }
    }

    pub fn is_animated(&self) -> bool {
        self.animated
    }

    /// Whether it places its object the same at every time in [a, b] (seconds).
    pub fn constant_over(&self, a: f64, b: f64) -> bool {
        let (a, b) = (a as f32, b as f32);
        self.segments.iter().all(|s| match s {
            MotionSegment::Fixed(_) => true,
            MotionSegment::Animated(n) => n.constant_over(a, b),
        })
    }

    pub fn key_times(&self) -> &[f32] {
        &self.key_times
    }

    /// Object-to-world transform at time t (seconds on the animation clock). Inline: the camera
    /// evaluates it for every primary ray, and a call cost about 0.35 % of a render's
    /// instructions.
    #[inline]
    pub fn at(&self, t: f64) -> Affine3A {
        let t = t as f32;
        let local = |s: &MotionSegment| match s {
            MotionSegment::Fixed(f) => *f,
            MotionSegment::Animated(n) => n.local(t),
        };
        // Starting from the root segment rather than the identity saves a product per call
        // (the camera evaluates its motion for every primary ray); the result is the same.
        let mut segments = self.segments.iter();
        let root = segments.next().map_or(Affine3A::IDENTITY, local);
        segments.fold(root, |m, s| m * local(s))
    }

    /// Conservative world bounds of an object-space box over the whole animation.
    pub fn swept_bounds(&self, local: &Aabb) -> Aabb {
        // Before the first key and after the last the animation holds; t = 0 may lie outside.
        let (first, last) = (self.key_times.first().map_or(0.0, |&t| t as f64), self.key_times.last().map_or(0.0, |&t| t as f64));
        self.swept_bounds_over(local, first.min(0.0), last.max(0.0))
    }

    /// Conservative world bounds of an object-space box over the times [a, b].
    ///
    /// The transform is sampled densely between a, the key times inside and b; the box is
    /// padded by the largest displacement of its corners between consecutive samples, which
    /// bounds the motion of the chord-sampled path for the smooth TRS interpolants used here.
    pub fn swept_bounds_over(&self, local: &Aabb, a: f64, b: f64) -> Aabb {
        if !self.animated || local.is_empty() || self.constant_over(a, b) {
            return local.transformed(&self.at(a));
        }
        const STEPS: usize = 32;
        let inside = self.key_times.iter().map(|&t| t as f64).filter(|&t| t > a && t < b);
        let ends: Vec<f64> = std::iter::once(a).chain(inside).chain(std::iter::once(b)).collect();
        let mut times: Vec<f64> = ends.windows(2).flat_map(|w| (0..STEPS).map(move |i| w[0] + (w[1] - w[0]) * i as f64 / STEPS as f64)).collect();
        times.push(b);
        let mut out = Aabb::EMPTY;
        let mut pad = 0.0f32;
        let mut prev: Option<Aabb> = None;
        for &t in &times {
            let b = local.transformed(&self.at(t));
            if let Some(p) = prev {
                pad = pad.max((b.min - p.min).abs().max_element()).max((b.max - p.max).abs().max_element());
            }
            out = out.union(&b);
            prev = Some(b);
        }
        out.padded(pad + 1e-4 * out.extent().max_element())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A track of `keys` random keys (values and tangents in [−2, 2]) at increasing times.
    fn random_track(rng: &mut crate::rng::SequentialRng, interpolation: Interpolation, keys: usize) -> Track<f32> {
        let mut t = rng.next_f32() - 0.5;
        let times = (0..keys)
            .map(|_| {
                t += 0.05 + rng.next_f32();
                t
            })
            .collect();
        let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        Track { interpolation, times, values: (0..keys * per_key).map(|_| 4.0 * rng.next_f32() - 2.0).collect() }
    }

    #[test]
    fn a_track_stays_within_its_bound_and_step_and_linear_bounds_are_reached() {
        let mut rng = crate::rng::SequentialRng::new(17);
        for interpolation in [Interpolation::Step, Interpolation::Linear, Interpolation::CubicSpline] {
            for _ in 0..200 {
                let keys = 1 + (rng.next_u64() % 6) as usize;
                let track = random_track(&mut rng, interpolation, keys);
                let (first, last) = track.time_range();
                let a = first - 1.0 + (last - first + 2.0) * rng.next_f32();
                let b = if rng.next_f32() < 0.2 { f32::INFINITY } else { a + 3.0 * rng.next_f32() + 1e-3 };
                let a = if rng.next_f32() < 0.1 { f32::NEG_INFINITY } else { a };
                let bound = track.bound(a, b);
                // Dense samples of [a, b), and the keys inside, where the largest values of
                // step and linear tracks are.
                let (lo, hi) = (a.max(first - 1.0), b.min(last + 1.0));
                let samples = (0..2000).map(|k| lo + (hi - lo) * k as f32 / 2000.0).chain(track.times.iter().copied().filter(|&t| a <= t && t < b));
                let largest = samples.map(|t| track.sample(t).abs()).fold(0.0f32, f32::max);
                assert!(largest <= bound * (1.0 + 1e-6) + 1e-6, "{interpolation:?} over [{a}, {b}): |value| {largest} above the bound {bound}");
                if interpolation != Interpolation::CubicSpline {
                    let reached = if interpolation == Interpolation::Linear && b.is_finite() { largest.max(track.sample(b).abs()) } else { largest };
                    assert!(bound <= reached + 1e-5, "{interpolation:?} over [{a}, {b}): bound {bound}, largest value {reached}");
                }
            }
        }
    }

    #[test]
    fn a_track_is_constant_only_where_every_interpolated_value_is_the_same() {
        // Held from 1 s to 2 s, moving before and after.
        let held = |interpolation| {
            let per_key: &[f32] = &[0.0, 1.0, 1.0, 3.0];
            let values = match interpolation {
                Interpolation::CubicSpline => per_key.iter().flat_map(|&v| [0.0, v, 0.0]).collect(),
                _ => per_key.to_vec(),
            };
            Track { interpolation, times: vec![0.0, 1.0, 2.0, 3.0], values }
        };
        for interpolation in [Interpolation::Step, Interpolation::Linear, Interpolation::CubicSpline] {
            let k = held(interpolation);
            assert!(k.constant_over(1.0, 2.0) && k.constant_over(1.2, 1.9) && k.constant_over(3.0, 9.0) && k.constant_over(-5.0, 0.0), "{interpolation:?}");
            assert!(!k.constant_over(1.5, 3.5) && !k.constant_over(0.5, 1.5), "{interpolation:?}");
            // A step holds its value until the next key.
            assert_eq!(k.constant_over(0.2, 0.9), interpolation == Interpolation::Step, "{interpolation:?}");
            assert_eq!(k.constant_over(1.5, 2.5), interpolation == Interpolation::Step, "{interpolation:?}");
        }
        let mut k = held(Interpolation::CubicSpline);
        k.values[5] = 0.5;
        assert!(!k.constant_over(1.2, 1.9), "an out-tangent bends the held segment");
        let v = Visibility::from_keys(&[0.0, 1.0], &[true, false]);
        assert!(v.constant_over(0.0, 0.99) && v.constant_over(1.0, 5.0) && !v.constant_over(0.5, 1.0));
    }

    #[test]
    fn a_colour_is_bounded_by_zero_while_hidden_and_by_its_keys_while_shown() {
        let ramp = Track { interpolation: Interpolation::Linear, times: vec![0.0, 2.0], values: vec![1.0, 3.0] };
        let c = KeyedColor { scale_keys: Some(ramp), shown: Some(Visibility::from_keys(&[0.0, 1.0, 1.5], &[true, false, true])), ..KeyedColor::constant(Rgb::new(1.0, 0.5, 0.0)) };
        assert_eq!(c.bound(0.0, 0.5), Rgb::new(1.5, 0.75, 0.0));
        assert_eq!(c.bound(1.0, 1.5), Rgb::ZERO, "hidden over [1, 1.5)");
        assert_eq!(c.bound(1.2, 1.6), Rgb::new(2.6, 1.3, 0.0), "shown again from 1.5");
        assert_eq!(c.bound(f32::NEG_INFINITY, f32::INFINITY), Rgb::new(3.0, 1.5, 0.0));
        let mut times = c.change_times();
        times.sort_by(f32::total_cmp);
        assert_eq!(times, [0.0, 1.0, 1.5, 2.0]);
        assert!(!c.is_stepwise());
    }

    #[test]
    fn slerp_takes_shortest_arc() {
        let a = Quat::from_xyzw(0.0, 0.0, 0.707_106_77, -0.707_106_77);
        let b = Quat::IDENTITY;
        let m = slerp_shortest(a, b, 0.5);
        // -a and b are 90 degrees apart about z; the midpoint is a 315 degree (= -45) turn.
        let expect = Quat::from_rotation_z(-std::f32::consts::FRAC_PI_4);
        assert!(m.dot(expect).abs() > 0.9999, "{m:?}");
    }

    #[test]
    fn visibility_steps_like_a_step_track_and_combines() {
        let blink = Visibility::from_keys(&[0.5, 1.0, 2.0, 2.0, 3.0], &[true, false, false, true, true]);
        // Before the first key its value; each key holds until the next; of two keys at one
        // time the later; a key that repeats the value changes nothing.
        let at = |v: &Visibility| [0.0, 0.5, 0.99, 1.0, 1.99, 2.0, 2.5, 3.0, 9.0].map(|t| v.at(t));
        assert_eq!(at(&blink), [true, true, true, false, false, true, true, true, true]);
        assert_eq!(blink.change_times().collect::<Vec<_>>(), [1.0, 2.0]);
        let late = Visibility::from_keys(&[0.0, 1.5], &[false, true]);
        let both = blink.and(&late);
        assert_eq!(at(&both), [false, false, false, false, false, true, true, true, true]);
        assert_eq!(both.change_times().collect::<Vec<_>>(), [2.0]);
        assert_eq!(both, late.and(&blink));
        assert_eq!(blink.and(&Visibility::constant(true)), blink);
        assert_eq!(blink.and(&Visibility::constant(false)).fixed(), Some(false));
        assert_eq!(Visibility::from_keys(&[0.0, 1.0], &[true, true]).fixed(), Some(true));
        assert_eq!(blink.fixed(), None);
    }

    #[test]
    fn step_and_clamp() {
        let tr = Track { interpolation: Interpolation::Step, times: vec![1.0, 2.0], values: vec![Vec3::X, Vec3::Y] };
        assert_eq!(tr.sample(0.0), Vec3::X);
        assert_eq!(tr.sample(1.99), Vec3::X);
        assert_eq!(tr.sample(2.0), Vec3::Y);
        assert_eq!(tr.sample(5.0), Vec3::Y);
    }
}
