//! Meshes whose vertices move with time: glTF skins and animated morph target weights.
//!
//! A deformation is evaluated exactly (as the glTF spec defines skinning and morphing) at key
//! times on a fixed grid, every `KEY_STEP` = 1/240 s, so that the frame times of 24, 30, 48, 60,
//! 120 and 240 fps all fall on keys. Between two keys each vertex moves on the straight line
//! joining its two key positions, as Embree's and Cycles' motion steps do: a frame rendered
//! without shutter sees the exact pose, and motion blur integrates the piecewise-linear motion
//! (exact where the vertices move linearly, within ~h²·|acceleration| / 8 elsewhere: 10⁻⁴ m for
//! a point 1 m from a joint that turns once a second).
//!
//! Queries at a key time (every frame without shutter) use that key's pose with a BVH over it,
//! packed as a rigid mesh's (`tri4`); queries between keys use a block of `BLOCK_SEGMENTS`
//! intervals: its keys' vertices and a BVH over each triangle's bounds across them. Blocks are
//! built when a query first needs them and kept up to `BLOCK_CACHE_BYTES` per deformation (the
//! earliest made go first), so memory follows the times being rendered, not the animation's
//! length; each thread keeps the last few blocks it used, so a ray that finds its block there
//! takes no lock. What a block holds is a function of the deformation
//! alone, whichever thread builds it, so renders stay deterministic.

use std::cell::RefCell;
use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use super::bvh::Bvh;
use super::mesh::{intersect_triangle, TriangleHit, TriangleMesh};
use super::tri4::PackedBvh;
use crate::animation::{Interpolation, Motion, Track};
use crate::math::{Aabb, Affine3A, Vec3, Vec4};

/// Seconds between the keys a deformation is evaluated at exactly.
pub const KEY_STEP: f64 = 1.0 / 240.0;

/// Key intervals per block (1/60 s): fewer blocks to build against looser boxes in each.
const BLOCK_SEGMENTS: usize = 4;

/// A time within this fraction of a key interval of a key is that key (frame times such as 7/30
/// s land on keys only up to rounding).
const KEY_SNAP: f64 = 1e-6;

/// The blocks of one deformation kept for reuse (estimated size).
const BLOCK_CACHE_BYTES: usize = 256 << 20;

/// The blocks each thread keeps at hand, over all deformations.
const RECENT_BLOCKS: usize = 8;

/// Linear blend skinning by a glTF skin: each vertex moves with the weighted sum of its joints'
/// matrices (joint world transform × inverse bind matrix), in the skin's world space.
#[derive(Clone, Debug)]
pub struct Skin {
    /// Each joint's world transform over time.
    pub joints: Vec<Motion>,
    pub inverse_bind: Vec<Affine3A>,
    /// The (joint, weight) pairs of vertex v are `influences[starts[v]..starts[v + 1]]`, with
    /// positive weights summing to 1. A vertex without any keeps its bind-space position.
    pub influences: Vec<(u32, f32)>,
    pub starts: Vec<u32>,
}

/// The displacements of one morph target (glTF 3.7.2.2); tangent displacements are xyz only.
#[derive(Clone, Debug, Default)]
pub struct MorphTarget {
    pub positions: Option<Vec<Vec3>>,
    pub normals: Option<Vec<Vec3>>,
    pub tangents: Option<Vec<Vec3>>,
}

/// Morph targets with animated weights: one track per target.
#[derive(Clone, Debug)]
pub struct Morph {
    pub targets: Vec<MorphTarget>,
    pub weights: Vec<Track<f32>>,
}

/// The mesh's vertex attributes at one time (object space of the instance).
#[derive(Clone, Debug)]
pub struct VertexPose {
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    pub tangents: Option<Vec<Vec4>>,
}

impl VertexPose {
    /// Adds `w` times the target's displacements (glTF 3.7.2.2; directions are left
    /// unnormalised); returns whether the normals and the tangents moved.
    pub fn add_target(&mut self, target: &MorphTarget, w: f32) -> (bool, bool) {
        if w == 0.0 {
            return (false, false);
        }
        if let Some(d) = &target.positions {
            self.positions.iter_mut().zip(d).for_each(|(p, d)| *p += w * *d);
        }
        let normals = match (self.normals.as_mut(), &target.normals) {
            (Some(n), Some(d)) => {
                n.iter_mut().zip(d).for_each(|(n, d)| *n += w * *d);
                true
            }
            _ => false,
        };
        let tangents = match (self.tangents.as_mut(), &target.tangents) {
            (Some(t), Some(d)) => {
                t.iter_mut().zip(d).for_each(|(t, d)| *t += (w * *d).extend(0.0));
                true
            }
            _ => false,
        };
        (normals, tangents)
    }

    /// Makes the normals (if `normals`) and the tangents' directions (if `tangents`) unit
    /// length again; zero where they vanished.
    pub fn renormalise(&mut self, normals: bool, tangents: bool) {
        if let (Some(n), true) = (self.normals.as_mut(), normals) {
            n.iter_mut().for_each(|n| *n = n.normalize_or_zero());
        }
        if let (Some(t), true) = (self.tangents.as_mut(), tangents) {
            t.iter_mut().for_each(|t| *t = t.truncate().normalize_or_zero().extend(t.w));
        }
    }
}

/// A triangle's corners at one time, with their normals and tangents where the mesh has them
/// (unnormalised blends of two keys').
#[derive(Clone, Copy, Debug)]
pub struct Corners {
    pub positions: [Vec3; 3],
    pub normals: Option<[Vec3; 3]>,
    pub tangents: Option<[Vec4; 3]>,
}

/// How a mesh's vertices move: morphing first, then skinning, as glTF orders them.
#[derive(Debug)]
pub struct Deformation {
    morph: Option<Morph>,
    skin: Option<Skin>,
    /// Key k is at time (first_key + k) · KEY_STEP.
    first_key: i64,
    keys: usize,
    /// Identifies this deformation in the threads' recent blocks.
    id: u64,
    cache: Mutex<BlockCache>,
    cache_bytes: usize,
}

static NEXT_DEFORMATION_ID: AtomicU64 = AtomicU64::new(0);

/// The keys a block holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Span {
    /// Key k alone.
    Key(usize),
    /// Keys BLOCK_SEGMENTS · b ..= BLOCK_SEGMENTS · (b + 1), as far as they go.
    Segments(usize),
}

#[derive(Debug)]
struct Block {
    keys: Vec<VertexPose>,
    bvh: BlockBvh,
}

#[derive(Debug)]
enum BlockBvh {
    /// A key's triangles, packed as a rigid mesh's are (the same queries, bit for bit the same
    /// answers as the scalar test).
    Key(PackedBvh),
    /// Over each triangle's bounds across the block's keys; leaves test blended corners.
    Blended(Bvh),
}

type SharedBlock = Arc<OnceLock<Block>>;

/// The blocks made so far, oldest first in `made` with their estimated sizes.
#[derive(Debug, Default)]
struct BlockCache {
    blocks: HashMap<Span, SharedBlock>,
    made: VecDeque<(Span, usize)>,
    bytes: usize,
}

thread_local! {
    /// This thread's last blocks: (deformation, span, block).
    static RECENT: RefCell<VecDeque<(u64, Span, SharedBlock)>> = const { RefCell::new(VecDeque::new()) };
}

/// Where in the key grid a time falls: the block, its earlier key there and the blend towards
/// the next one (0 for a key block).
#[derive(Clone, Copy)]
struct Between {
    span: Span,
    key: usize,
    s: f32,
}

impl Deformation {
    /// A deformation over the times where its tracks and joints move (it holds still before and
    /// after them).
    pub fn new(morph: Option<Morph>, skin: Option<Skin>) -> Deformation {
        let mut times: Vec<f32> = Vec::new();
        if let Some(m) = &morph {
            m.weights.iter().for_each(|w| times.extend_from_slice(&w.times));
        }
        if let Some(s) = &skin {
            s.joints.iter().for_each(|j| times.extend_from_slice(j.key_times()));
        }
        let lo = times.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = times.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let (first_key, last_key) =
            if lo <= hi { ((lo as f64 / KEY_STEP).floor() as i64, (hi as f64 / KEY_STEP).ceil() as i64) } else { (0, 0) };
        let keys = (last_key - first_key + 1) as usize;
        let id = NEXT_DEFORMATION_ID.fetch_add(1, Ordering::Relaxed);
        Deformation { morph, skin, first_key, keys, id, cache: Mutex::default(), cache_bytes: BLOCK_CACHE_BYTES }
    }

    /// The same, keeping blocks up to `bytes` (estimated) instead of `BLOCK_CACHE_BYTES`.
    pub fn with_cache_budget(mut self, bytes: usize) -> Deformation {
        self.cache_bytes = bytes;
        self
    }

    pub fn skin(&self) -> Option<&Skin> {
        self.skin.as_ref()
    }

    pub fn morph(&self) -> Option<&Morph> {
        self.morph.as_ref()
    }

    /// The number of key times the deformation is evaluated at.
    pub fn key_count(&self) -> usize {
        self.keys
    }

    /// The time of key k.
    pub fn key_time(&self, k: usize) -> f64 {
        (self.first_key + k as i64) as f64 * KEY_STEP
    }

    /// The exact pose of `mesh`'s vertices at `time`: morph weights at that time added to the
    /// rest attributes, then the skin's joints at that time; directions renormalised.
    pub fn pose(&self, mesh: &TriangleMesh, time: f64) -> VertexPose {
        let mut pose = VertexPose { positions: mesh.positions.clone(), normals: mesh.normals.clone(), tangents: mesh.tangents.clone() };
        if let Some(m) = &self.morph {
            for (target, track) in m.targets.iter().zip(&m.weights) {
                pose.add_target(target, track.sample(time as f32));
            }
        }
        if let Some(skin) = &self.skin {
            let matrices: Vec<Affine3A> = skin.joints.iter().zip(&skin.inverse_bind).map(|(j, ib)| j.at(time) * *ib).collect();
            for v in 0..pose.positions.len() {
                let influences = &skin.influences[skin.starts[v] as usize..skin.starts[v + 1] as usize];
                if influences.is_empty() {
                    continue;
                }
                let m = blend(&matrices, influences);
                pose.positions[v] = m.transform_point3(pose.positions[v]);
                if let Some(n) = pose.normals.as_mut() {
                    // Normals go with the inverse transpose (joints may scale unevenly).
                    n[v] = m.matrix3.inverse().transpose() * n[v];
                }
                if let Some(t) = pose.tangents.as_mut() {
                    t[v] = m.transform_vector3(t[v].truncate()).extend(t[v].w);
                }
            }
        }
        pose.renormalise(true, true);
        pose
    }

    /// Bounds of the mesh's vertices over all time, in the instance's object space: each
    /// vertex's box over the range of its morph weights, carried by every joint that moves it
    /// over that joint's whole motion. A skinned vertex is a convex blend of its joints'
    /// carried points, so it stays within the union.
    pub fn bounds(&self, mesh: &TriangleMesh) -> Aabb {
        let mut boxes: Vec<Aabb> = mesh.positions.iter().map(|&p| Aabb::from_point(p)).collect();
        if let Some(m) = &self.morph {
            for (target, track) in m.targets.iter().zip(&m.weights) {
                let Some(d) = &target.positions else { continue };
                let (lo, hi) = weight_range(track);
                for (b, d) in boxes.iter_mut().zip(d) {
                    b.min += (lo * *d).min(hi * *d);
                    b.max += (lo * *d).max(hi * *d);
                }
            }
        }
        let Some(skin) = &self.skin else { return boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(b)) };
        let mut moved = vec![Aabb::EMPTY; skin.joints.len()];
        let mut out = Aabb::EMPTY;
        for (v, b) in boxes.iter().enumerate() {
            let influences = &skin.influences[skin.starts[v] as usize..skin.starts[v + 1] as usize];
            if influences.is_empty() {
                out = out.union(b);
            }
            for &(j, _) in influences {
                moved[j as usize] = moved[j as usize].union(b);
            }
        }
        for (j, b) in moved.iter().enumerate().filter(|(_, b)| !b.is_empty()) {
            out = out.union(&skin.joints[j].swept_bounds(&b.transformed(&skin.inverse_bind[j])));
        }
        out
    }

    /// Bounds of the mesh's vertices at the times [a, b] (a shutter), in the instance's object
    /// space: the exact poses at the keys around [a, b], between which each vertex moves on a
    /// straight line (padded for the rounding of that blend). Over more than `MOST_KEYS` keys,
    /// the bounds over all time.
    pub fn bounds_over(&self, mesh: &TriangleMesh, a: f64, b: f64) -> Aabb {
        const MOST_KEYS: usize = 64;
        let key = |t: f64| (t / KEY_STEP - self.first_key as f64).clamp(0.0, (self.keys - 1) as f64);
        let (first, last) = (key(a).floor() as usize, key(b).ceil() as usize);
        if last + 1 - first > MOST_KEYS {
            return self.bounds(mesh);
        }
        let posed = (first..=last).flat_map(|k| self.pose(mesh, self.key_time(k)).positions).fold(Aabb::EMPTY, |mut b, p| {
            b.grow(p);
            b
        });
        posed.padded(1e-5 * posed.extent().max_element())
    }

    /// The closest hit of the ray (object space) on the mesh as it is at `time`.
    pub fn intersect(&self, mesh: &TriangleMesh, o: Vec3, d: Vec3, t_max: f32, time: f64) -> Option<(u32, TriangleHit)> {
        let at = self.locate(time);
        self.with_block(mesh, at.span, |block| match &block.bvh {
            BlockBvh::Key(packed) => packed.intersect(o, d, t_max),
            BlockBvh::Blended(bvh) => {
                let mut best = None;
                bvh.traverse(o, d, t_max, |prim, t_max| match intersect_triangle(block.positions(mesh, at, prim), o, d, t_max) {
                    Some(h) => {
                        best = Some((prim, h));
                        h.t
                    }
                    None => t_max,
                });
                best
            }
        })
    }

    /// Whether the mesh as it is at `time` blocks the open segment (0, t_max) of the ray.
    pub fn occluded(&self, mesh: &TriangleMesh, o: Vec3, d: Vec3, t_max: f32, time: f64) -> bool {
        let at = self.locate(time);
        self.with_block(mesh, at.span, |block| match &block.bvh {
            BlockBvh::Key(packed) => packed.occluded(o, d, t_max),
            BlockBvh::Blended(bvh) => {
                let blocked = |prim, t_max| if intersect_triangle(block.positions(mesh, at, prim), o, d, t_max).is_some() { -1.0 } else { t_max };
                bvh.traverse(o, d, t_max, blocked) < 0.0
            }
        })
    }

    /// Triangle `prim` at `time`, as the ray queries see it (the same corners bit for bit, so
    /// a hit's address poses where the ray met the surface).
    pub fn corners(&self, mesh: &TriangleMesh, prim: u32, time: f64) -> Corners {
        let at = self.locate(time);
        self.with_block(mesh, at.span, |block| {
            let [i0, i1, i2] = mesh.indices[prim as usize].map(|i| i as usize);
            let (a, b) = block.pair(at);
            let normals = match (&a.normals, &b.normals) {
                (Some(na), Some(nb)) => Some([i0, i1, i2].map(|i| na[i] * (1.0 - at.s) + nb[i] * at.s)),
                _ => None,
            };
            let tangents = match (&a.tangents, &b.tangents) {
                (Some(ta), Some(tb)) => Some([i0, i1, i2].map(|i| (ta[i].truncate() * (1.0 - at.s) + tb[i].truncate() * at.s).extend(ta[i].w))),
                _ => None,
            };
            Corners { positions: block.positions(mesh, at, prim), normals, tangents }
        })
    }

    fn locate(&self, time: f64) -> Between {
        let last = self.keys - 1;
        let mut k = time / KEY_STEP - self.first_key as f64;
        if (k - k.round()).abs() < KEY_SNAP {
            k = k.round();
        }
        let k = if k.is_nan() { 0.0 } else { k.clamp(0.0, last as f64) };
        if k.fract() == 0.0 {
            return Between { span: Span::Key(k as usize), key: 0, s: 0.0 };
        }
        let j = k.floor() as usize;
        Between { span: Span::Segments(j / BLOCK_SEGMENTS), key: j % BLOCK_SEGMENTS, s: (k - j as f64) as f32 }
    }

    /// Runs `f` on the block of `span`, from this thread's recent blocks, else from the shared
    /// cache (made there if it is not).
    fn with_block<R>(&self, mesh: &TriangleMesh, span: Span, f: impl FnOnce(&Block) -> R) -> R {
        RECENT.with(|recent| {
            if let Ok(r) = recent.try_borrow() {
                if let Some(block) = r.iter().find(|(id, s, _)| *id == self.id && *s == span).and_then(|(_, _, b)| b.get()) {
                    return f(block);
                }
            }
            let shared = self.shared_block(mesh, span);
            let block = shared.get_or_init(|| self.build(mesh, span));
            if let Ok(mut r) = recent.try_borrow_mut() {
                r.retain(|(id, s, _)| !(*id == self.id && *s == span));
                if r.len() == RECENT_BLOCKS {
                    r.pop_front();
                }
                r.push_back((self.id, span, shared.clone()));
            }
            f(block)
        })
    }

    /// The shared cache's block of `span`, entered (not yet made) if it is not there; entering
    /// one drops the oldest beyond the budget (threads holding them keep them until done).
    fn shared_block(&self, mesh: &TriangleMesh, span: Span) -> SharedBlock {
        let mut cache = self.cache.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(b) = cache.blocks.get(&span) {
            return b.clone();
        }
        let block: SharedBlock = Arc::default();
        let bytes = self.span_keys(span).count() * pose_bytes(mesh) + mesh.triangle_count() * 64;
        cache.blocks.insert(span, block.clone());
        cache.made.push_back((span, bytes));
        cache.bytes += bytes;
        while cache.bytes > self.cache_bytes && cache.made.len() > 1 {
            let (old, size) = cache.made.pop_front().unwrap();
            cache.blocks.remove(&old);
            cache.bytes -= size;
        }
        block
    }

    fn span_keys(&self, span: Span) -> std::ops::RangeInclusive<usize> {
        match span {
            Span::Key(k) => k..=k,
            Span::Segments(b) => b * BLOCK_SEGMENTS..=(b * BLOCK_SEGMENTS + BLOCK_SEGMENTS).min(self.keys - 1),
        }
    }

    fn build(&self, mesh: &TriangleMesh, span: Span) -> Block {
        let keys: Vec<VertexPose> = self.span_keys(span).map(|k| self.pose(mesh, self.key_time(k))).collect();
        if let Span::Key(_) = span {
            let p = &keys[0].positions;
            let packed = PackedBvh::build(mesh.triangle_count(), |prim| mesh.indices[prim as usize].map(|i| p[i as usize]));
            return Block { keys, bvh: BlockBvh::Key(packed) };
        }
        let boxes: Vec<Aabb> = (0..mesh.triangle_count())
            .map(|prim| {
                let [i0, i1, i2] = mesh.indices[prim].map(|i| i as usize);
                let b = keys.iter().fold(Aabb::EMPTY, |b, k| b.union(&Aabb::from_triangle([k.positions[i0], k.positions[i1], k.positions[i2]])));
                // The blend of two keys' corners rounds; the box must still hold it.
                b.padded(b.min.abs().max(b.max.abs()).max_element() * 4.0 * f32::EPSILON)
            })
            .collect();
        Block { keys, bvh: BlockBvh::Blended(Bvh::build(&boxes)) }
    }
}

/// The bytes of one pose of `mesh`'s vertices.
fn pose_bytes(mesh: &TriangleMesh) -> usize {
    let per_vertex = 12 + if mesh.normals.is_some() { 12 } else { 0 } + if mesh.tangents.is_some() { 16 } else { 0 };
    mesh.positions.len() * per_vertex
}

impl Block {
    #[inline]
    fn pair(&self, at: Between) -> (&VertexPose, &VertexPose) {
        (&self.keys[at.key], &self.keys[(at.key + 1).min(self.keys.len() - 1)])
    }

    /// The corners of `prim` blended between the two keys: exactly a key's at s = 0 and 1.
    #[inline]
    fn positions(&self, mesh: &TriangleMesh, at: Between, prim: u32) -> [Vec3; 3] {
        let (a, b) = self.pair(at);
        mesh.indices[prim as usize].map(|i| a.positions[i as usize] * (1.0 - at.s) + b.positions[i as usize] * at.s)
    }
}

/// The weighted sum of joint matrices.
fn blend(matrices: &[Affine3A], influences: &[(u32, f32)]) -> Affine3A {
    let mut m = Affine3A::ZERO;
    for &(j, w) in influences {
        let a = &matrices[j as usize];
        m.matrix3 += a.matrix3 * w;
        m.translation += a.translation * w;
    }
    m
}

/// The least and greatest value a weight track takes (cubic segments sampled densely and padded
/// by the largest step between samples, as `Motion::swept_bounds` does).
fn weight_range(track: &Track<f32>) -> (f32, f32) {
    let fold = |(lo, hi): (f32, f32), v: f32| (lo.min(v), hi.max(v));
    match track.interpolation {
        Interpolation::Step | Interpolation::Linear => track.values.iter().copied().fold((f32::INFINITY, f32::NEG_INFINITY), fold),
        Interpolation::CubicSpline => {
            const STEPS: usize = 32;
            let (mut range, mut pad, mut prev) = ((f32::INFINITY, f32::NEG_INFINITY), 0.0f32, None::<f32>);
            for w in track.times.windows(2) {
                for i in 0..=STEPS {
                    let v = track.sample(w[0] + (w[1] - w[0]) * i as f32 / STEPS as f32);
                    if let Some(p) = prev {
                        pad = pad.max((v - p).abs());
                    }
                    prev = Some(v);
                    range = fold(range, v);
                }
            }
            range = fold(range, track.sample(track.times[0]));
            (range.0 - pad, range.1 + pad)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::animation::{NodeGraph, NodeMotion};
    use crate::math::Quat;
    use crate::rng::SequentialRng;

    /// A strip of quads along +y, its upper half bound to a joint that turns about z at y = 1
    /// (SimpleSkin's layout) and also morphed by a target that pushes it along +x.
    fn strip() -> (TriangleMesh, Deformation) {
        let rows = 9;
        let positions: Vec<Vec3> = (0..rows).flat_map(|r| [Vec3::new(-0.5, r as f32 * 0.25, 0.0), Vec3::new(0.5, r as f32 * 0.25, 0.0)]).collect();
        let indices = (0..rows as u32 - 1).flat_map(|r| [[2 * r, 2 * r + 1, 2 * r + 3], [2 * r, 2 * r + 3, 2 * r + 2]]).collect();
        let mut mesh = TriangleMesh::new("strip", positions.clone(), indices);
        mesh.normals = Some(vec![Vec3::Z; positions.len()]);
        let mut graph = NodeGraph::default();
        let root = graph.add(NodeMotion::fixed("root", Affine3A::from_translation(Vec3::Y)), None);
        let mut arm = NodeMotion::fixed("arm", Affine3A::IDENTITY);
        arm.rotation = Some(Track {
            interpolation: Interpolation::Linear,
            times: vec![0.0, 1.0],
            values: vec![Quat::IDENTITY, Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)],
        });
        let arm = graph.add(arm, Some(root));
        let (mut influences, mut starts) = (Vec::new(), vec![0]);
        for p in &positions {
            let w = (p.y - 0.5).clamp(0.0, 1.0);
            if w < 1.0 {
                influences.push((0, 1.0 - w));
            }
            if w > 0.0 {
                influences.push((1, w));
            }
            starts.push(influences.len() as u32);
        }
        let inverse_bind = vec![Affine3A::from_translation(-Vec3::Y); 2];
        let skin = Skin { joints: vec![Motion::from_graph(&graph, root), Motion::from_graph(&graph, arm)], inverse_bind, influences, starts };
        let push = MorphTarget { positions: Some(positions.iter().map(|p| Vec3::X * p.y * 0.1).collect()), ..Default::default() };
        let weights = Track { interpolation: Interpolation::CubicSpline, times: vec![0.0, 0.6], values: vec![0.0, 0.0, 3.0, 0.0, 1.0, 0.0] };
        let deformation = Deformation::new(Some(Morph { targets: vec![push], weights: vec![weights] }), Some(skin));
        (mesh, deformation)
    }

    fn random_ray(rng: &mut SequentialRng) -> (Vec3, Vec3) {
        let o = Vec3::new(rng.next_f32() * 4.0 - 2.0, rng.next_f32() * 4.0 - 1.0, 2.0);
        let target = Vec3::new(rng.next_f32() * 3.0 - 1.5, rng.next_f32() * 3.0 - 0.5, 0.0);
        (o, target - o)
    }

    /// Exact at keys, by hand: at 1 s the arm has turned 90° about (0, 1) and the morph weight
    /// is back at 1 (its key value at 0.6 s); a vertex bound to both joints by halves lands
    /// halfway between its two carried points.
    #[test]
    fn poses_at_keys_are_the_spec_formula() {
        let (mesh, deformation) = strip();
        assert_eq!(deformation.key_time(0), 0.0);
        assert_eq!(deformation.key_count(), 241, "keys every 1/240 s over [0, 1]");
        let pose = deformation.pose(&mesh, 1.0);
        // Top corner (−0.5, 2): morphed to (−0.3, 2), fully on the arm: relative (−0.3, 1)
        // turned 90° → (−1, −0.3), at (−1, 0.7).
        assert!((pose.positions[16] - Vec3::new(-1.0, 0.7, 0.0)).length() < 1e-6, "{:?}", pose.positions[16]);
        // (0.5, 1) of weight 0.5 each: morphed to (0.6, 1); the root leaves it there, the arm
        // carries it to (0, 1.6): the blend is (0.3, 1.3).
        assert!((pose.positions[9] - Vec3::new(0.3, 1.3, 0.0)).length() < 1e-6, "{:?}", pose.positions[9]);
        // At rest (time 0, weight 0) the mesh is its bind pose.
        assert_eq!(deformation.pose(&mesh, 0.0).positions, mesh.positions);
    }

    /// Ray queries see the mesh as `corners` poses it, blended between the two keys around the
    /// time: every hit of the BVH walk is the closest of a brute-force test of every blended
    /// triangle, misses miss them all, and the occlusion query agrees. Also when the cache
    /// keeps a single block, so that blocks are dropped and made again all the time.
    #[test]
    fn queries_match_brute_force_on_blended_triangles() {
        let (mesh, deformation) = strip();
        queries_match_brute_force(&mesh, &deformation);
        assert!(deformation.cache.lock().unwrap().made.len() > 100);
        let (mesh, deformation) = strip();
        let deformation = deformation.with_cache_budget(1);
        queries_match_brute_force(&mesh, &deformation);
        assert_eq!(deformation.cache.lock().unwrap().made.len(), 1);
    }

    fn queries_match_brute_force(mesh: &TriangleMesh, deformation: &Deformation) {
        let bounds = deformation.bounds(mesh);
        let mut rng = SequentialRng::new(3);
        let mut hits = 0;
        for i in 0..4000 {
            let time = if i % 4 == 0 { (i / 4 % 241) as f64 / 240.0 } else { rng.next_f32() as f64 * 1.2 - 0.1 };
            let (o, d) = random_ray(&mut rng);
            let expect = (0..mesh.triangle_count() as u32)
                .filter_map(|prim| intersect_triangle(deformation.corners(mesh, prim, time).positions, o, d, f32::INFINITY).map(|h| (prim, h)))
                .min_by(|a, b| a.1.t.total_cmp(&b.1.t));
            let got = deformation.intersect(mesh, o, d, f32::INFINITY, time);
            assert_eq!(got.map(|(p, h)| (p, h.t)), expect.map(|(p, h)| (p, h.t)), "ray {i} at {time}");
            assert_eq!(deformation.occluded(mesh, o, d, f32::INFINITY, time), expect.is_some());
            if let Some((prim, _)) = got {
                hits += 1;
                for p in deformation.corners(mesh, prim, time).positions {
                    assert!(bounds.min.cmple(p).all() && p.cmple(bounds.max).all(), "{p:?} outside {bounds:?}");
                }
            }
        }
        assert!(hits > 800, "only {hits} hits");
    }

    /// Bounds over a shutter hold every corner the queries see during it, and are those of
    /// the keys around it: a sliver of the bounds over all time.
    #[test]
    fn bounds_over_a_shutter_hold_its_poses() {
        let (mesh, deformation) = strip();
        let whole = deformation.bounds(&mesh);
        let mut rng = SequentialRng::new(4);
        for _ in 0..200 {
            let a = rng.next_f64() * 1.2 - 0.1;
            let b = a + rng.next_f64() / 48.0;
            let bounds = deformation.bounds_over(&mesh, a, b);
            assert!(whole.min.cmple(bounds.min + 1e-4).all() && bounds.max.cmple(whole.max + 1e-4).all(), "{bounds:?} outside {whole:?}");
            for i in 0..=8 {
                let t = a + (b - a) * i as f64 / 8.0;
                for prim in 0..mesh.triangle_count() as u32 {
                    for p in deformation.corners(&mesh, prim, t).positions {
                        assert!(bounds.min.cmple(p).all() && p.cmple(bounds.max).all(), "at {t}: {p:?} outside {bounds:?}");
                    }
                }
            }
        }
        let instant = deformation.bounds_over(&mesh, 0.5, 0.5);
        assert!(instant.extent().x < 0.9 * whole.extent().x, "an instant's pose {instant:?}, all poses {whole:?}");
    }

    /// Between keys the corners are the linear blend of the two keys' exact poses, and they
    /// follow the exact pose to within the blend's error for this motion (a quarter turn a
    /// second at radius ≤ 1.1: ~1e-5 at h = 1/240 s).
    #[test]
    fn between_keys_vertices_move_on_chords() {
        let (mesh, deformation) = strip();
        let (t0, t1) = (deformation.key_time(100), deformation.key_time(101));
        let (a, b) = (deformation.pose(&mesh, t0), deformation.pose(&mesh, t1));
        let mut worst = 0.0f32;
        for s in [0.25f32, 0.5, 0.9] {
            let time = t0 + (t1 - t0) * s as f64;
            let exact = deformation.pose(&mesh, time);
            for prim in 0..mesh.triangle_count() as u32 {
                let c = deformation.corners(&mesh, prim, time);
                for (k, &v) in mesh.indices[prim as usize].iter().enumerate() {
                    let chord = a.positions[v as usize] * (1.0 - s) + b.positions[v as usize] * s;
                    assert!((c.positions[k] - chord).length() < 1e-6);
                    worst = worst.max((c.positions[k] - exact.positions[v as usize]).length());
                }
            }
        }
        assert!(worst > 0.0 && worst < 3e-5, "largest distance to the exact pose {worst}");
    }
}
