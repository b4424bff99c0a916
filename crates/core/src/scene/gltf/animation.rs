//! Animations: TRS channels become [`Track`]s on the nodes they target.
//!
//! All animations of the file play together on one clock that starts at 0 s; the scene's
//! duration is the latest key time of any channel. Morph-target `weights` channels are kept as
//! raw key values until the walk meets the node's mesh and knows its number of targets.

use std::collections::HashMap;

use gltf::json::accessor::Type;
use gltf::json::animation::{Interpolation as JInterp, Property};
use gltf::json::validation::Checked;

use super::data::{first_non_finite, read_floats, Ctx};
use crate::animation::{Interpolation, Track};
use crate::error::SceneResult;
use crate::math::{Quat, Vec3};
use crate::scene::ChannelInfo;

/// The tracks that animate one node, with the channel that set each (for messages).
#[derive(Default)]
pub(super) struct NodeTracks {
    pub translation: Option<(Track<Vec3>, String)>,
    pub rotation: Option<(Track<Quat>, String)>,
    pub scale: Option<(Track<Vec3>, String)>,
    pub weights: Option<(WeightKeys, String)>,
}

/// A `weights` channel's keys: for each key, one value per morph target (for CUBICSPLINE the
/// targets' in-tangents, then their values, then their out-tangents), the spec's layout.
pub(super) struct WeightKeys {
    pub interpolation: Interpolation,
    pub times: Vec<f32>,
    pub values: Vec<f32>,
}

impl WeightKeys {
    /// The number of weights per key (the number of morph targets it animates).
    pub fn targets(&self) -> usize {
        let per_key = if self.interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        self.values.len() / (self.times.len() * per_key)
    }

    /// One track per target.
    pub fn tracks(&self) -> Vec<Track<f32>> {
        let n = self.targets();
        let cubic = self.interpolation == Interpolation::CubicSpline;
        (0..n)
            .map(|k| {
                let values = if cubic {
                    (0..self.times.len()).flat_map(|i| (0..3).map(move |part| (i * 3 + part) * n + k)).map(|j| self.values[j]).collect()
                } else {
                    (0..self.times.len()).map(|i| self.values[i * n + k]).collect()
                };
                Track { interpolation: self.interpolation, times: self.times.clone(), values }
            })
            .collect()
    }
}

#[derive(Default)]
pub(super) struct Animations {
    pub tracks: HashMap<usize, NodeTracks>,
    /// What KHR_animation_pointer channels animate besides nodes.
    pub pointed: super::pointers::PointedTracks,
    pub channels: Vec<ChannelInfo>,
    pub duration: f32,
}

pub(super) enum Values {
    Vec3(Vec<Vec3>),
    Quat(Vec<Quat>),
    Weights(Vec<f32>),
}

/// Reads the key times of a sampler: finite, non-negative, non-decreasing.
fn read_times(ctx: &Ctx, el: &str, acc: usize) -> SceneResult<Vec<f32>> {
    let d = read_floats(ctx, acc, &[Type::Scalar], false, &format!("input of {el}"))?;
    if d.count == 0 {
        return Err(ctx.err(el, format!("input (accessors[{acc}]) has no keys")));
    }
    if let Some((i, v)) = first_non_finite(&d) {
        return Err(ctx.err(el, format!("input (accessors[{acc}]) key {i} has time {v}, which is not finite")));
    }
    let t: Vec<f32> = d.data.iter().map(|&v| v as f32).collect();
    if let Some(i) = t.iter().position(|&x| x < 0.0) {
        return Err(ctx.err(el, format!("input (accessors[{acc}]) key {i} has a negative time ({} s)", t[i])));
    }
    for i in 1..t.len() {
        if t[i] < t[i - 1] {
            return Err(ctx.err(
                el,
                format!(
                    "input (accessors[{acc}]) key times are not increasing: key {i} ({} s) comes after key {} ({} s)",
                    t[i],
                    i - 1,
                    t[i - 1]
                ),
            ));
        }
    }
    if t.windows(2).any(|w| w[0] == w[1]) {
        ctx.warn(el, format!("input (accessors[{acc}]) repeats a key time; the later key takes over at that time"));
    }
    Ok(t)
}

pub(super) fn read_values(ctx: &Ctx, el: &str, acc: usize, path: Property, expect: usize, cubic: bool) -> SceneResult<Values> {
    let usage = format!("output of {el}");
    let d = match path {
        Property::Translation | Property::Scale => read_floats(ctx, acc, &[Type::Vec3], false, &usage)?,
        // Rotations may be normalized integers (spec 5.1 "animation sampler output").
        Property::Rotation => read_floats(ctx, acc, &[Type::Vec4], true, &usage)?,
        // Weights may be normalized integers too; their count depends on the mesh's targets.
        Property::MorphTargetWeights => read_floats(ctx, acc, &[Type::Scalar], true, &usage)?,
    };
    let weights = path == Property::MorphTargetWeights;
    if weights && (d.count == 0 || !d.count.is_multiple_of(expect)) {
        let per = if cubic { " (3 per key and target for CUBICSPLINE)" } else { "" };
        return Err(ctx.err(el, format!("output (accessors[{acc}]) has {} weights, not a whole number per key for its {} keys{per}", d.count, expect / if cubic { 3 } else { 1 })));
    }
    if !weights && d.count != expect {
        let per = if cubic { " (3 per key for CUBICSPLINE: in-tangent, value, out-tangent)" } else { "" };
        return Err(ctx.err(el, format!("output (accessors[{acc}]) has {} values, expected {expect}{per}", d.count)));
    }
    if let Some((i, v)) = first_non_finite(&d) {
        return Err(ctx.err(el, format!("output (accessors[{acc}]) value {i} is {v}, which is not finite")));
    }
    Ok(match path {
        Property::Rotation => {
            let mut q = Vec::with_capacity(d.count);
            for (i, c) in d.data.chunks_exact(4).enumerate() {
                let v = Quat::from_xyzw(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32);
                // Tangents of a cubic spline are not unit quaternions; key values are normalised.
                let is_value = !cubic || i % 3 == 1;
                if is_value {
                    let l = v.length();
                    if l.is_nan() || l <= 1e-6 || l.is_infinite() {
                        return Err(ctx.err(el, format!("output (accessors[{acc}]) rotation {i} has length {l}, not a unit quaternion")));
                    }
                    q.push(v / l);
                } else {
                    q.push(v);
                }
            }
            Values::Quat(q)
        }
        Property::MorphTargetWeights => Values::Weights(d.data.iter().map(|&v| v as f32).collect()),
        _ => Values::Vec3(d.data.chunks_exact(3).map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)).collect()),
    })
}

/// A channel's sampler, read: interpolation and key times, with the output accessor still to
/// read (its type depends on what the channel animates).
pub(super) struct Keys {
    pub interpolation: Interpolation,
    pub name: &'static str,
    pub times: Vec<f32>,
    pub output: usize,
    /// The sampler's element name, for messages about its data.
    pub element: String,
}

impl Keys {
    pub fn cubic(&self) -> bool {
        self.interpolation == Interpolation::CubicSpline
    }

    /// The number of output values a property of one value per key needs.
    pub fn expected_values(&self) -> usize {
        self.times.len() * if self.cubic() { 3 } else { 1 }
    }
}

/// Reads sampler `si` of animation `ai`, which channel `channel` names.
pub(super) fn sampler_keys(ctx: &Ctx, ai: usize, si: usize, channel: &str) -> SceneResult<Keys> {
    let element = format!("animations[{ai}].samplers[{si}]");
    let sampler = ctx.root.animations[ai].samplers.get(si).ok_or_else(|| ctx.err(channel, format!("samplers[{si}] does not exist")))?;
    let (interpolation, name) = match sampler.interpolation {
        Checked::Valid(JInterp::Step) => (Interpolation::Step, "STEP"),
        Checked::Valid(JInterp::Linear) => (Interpolation::Linear, "LINEAR"),
        Checked::Valid(JInterp::CubicSpline) => (Interpolation::CubicSpline, "CUBICSPLINE"),
        Checked::Invalid => return Err(ctx.err(&element, "invalid interpolation")),
    };
    let times = read_times(ctx, &element, sampler.input.value())?;
    Ok(Keys { interpolation, name, times, output: sampler.output.value(), element })
}

impl Animations {
    /// Records a channel for `info` and the scene's duration.
    pub(super) fn record(&mut self, animation: &str, target: &str, name: String, path: &str, keys: &Keys) {
        let (start, end) = (keys.times[0], *keys.times.last().unwrap_or(&0.0));
        self.duration = self.duration.max(end);
        self.channels.push(ChannelInfo {
            animation: animation.to_string(),
            target: target.to_string(),
            node: name,
            path: path.to_string(),
            interpolation: keys.name.into(),
            keys: keys.times.len(),
            start,
            end,
        });
    }

    /// Reads the values of a channel on `node`'s `path` (from a node target or a
    /// KHR_animation_pointer to the node) and keeps them as the node's track for that path,
    /// unless an earlier channel animates it already.
    pub(super) fn add_node_channel(&mut self, ctx: &Ctx, animation: &str, channel: &str, node: usize, path: Property, keys: Keys) -> SceneResult<()> {
        let values = read_values(ctx, &keys.element, keys.output, path, keys.expected_values(), keys.cubic())?;
        let pname = match path {
            Property::Translation => "translation",
            Property::Rotation => "rotation",
            Property::Scale => "scale",
            Property::MorphTargetWeights => "weights",
        };
        let node_name = ctx.root.nodes[node].name.clone().unwrap_or_else(|| format!("node {node}"));
        self.record(animation, "node", node_name, pname, &keys);
        let entry = self.tracks.entry(node).or_default();
        let dup = |prev: &String| ctx.warn(channel, format!("nodes[{node}] {pname} is already animated by {prev}; this channel is ignored"));
        let Keys { interpolation, times, .. } = keys;
        match values {
            Values::Weights(values) => match &entry.weights {
                Some((_, prev)) => dup(prev),
                None => entry.weights = Some((WeightKeys { interpolation, times, values }, channel.to_string())),
            },
            Values::Vec3(v) => {
                let slot = if path == Property::Translation { &mut entry.translation } else { &mut entry.scale };
                match slot {
                    Some((_, prev)) => dup(prev),
                    None => *slot = Some((Track { interpolation, times, values: v }, channel.to_string())),
                }
            }
            Values::Quat(v) => match &entry.rotation {
                Some((_, prev)) => dup(prev),
                None => entry.rotation = Some((Track { interpolation, times, values: v }, channel.to_string())),
            },
        }
        Ok(())
    }
}

/// The name an animation goes by in `info`.
pub(super) fn animation_name(ctx: &Ctx, ai: usize) -> String {
    ctx.root.animations[ai].name.clone().unwrap_or_else(|| format!("animation {ai}"))
}

pub(super) fn load_animations(ctx: &Ctx) -> SceneResult<Animations> {
    let mut out = Animations::default();
    for (ai, anim) in ctx.root.animations.iter().enumerate() {
        let anim_name = animation_name(ctx, ai);
        for (ci, ch) in anim.channels.iter().enumerate() {
            let cel = format!("animations[{ai}].channels[{}]", ctx.leniency.channel(ai, ci));
            let si = ch.sampler.value();
            if si >= anim.samplers.len() {
                return Err(ctx.err(&cel, format!("samplers[{si}] does not exist")));
            }
            let node = ch.target.node.value();
            if node >= ctx.root.nodes.len() {
                return Err(ctx.err(&cel, format!("target node {node} does not exist")));
            }
            let path = match ch.target.path {
                Checked::Valid(p) => p,
                Checked::Invalid => return Err(ctx.err(&cel, "invalid target path")),
            };
            let keys = sampler_keys(ctx, ai, si, &cel)?;
            out.add_node_channel(ctx, &anim_name, &cel, node, path, keys)?;
        }
    }
    super::pointers::load_pointer_channels(ctx, &mut out)?;
    Ok(out)
}
