//! A binned-SAH bounding volume hierarchy over boxes, collapsed to an 8-wide tree.
//!
//! The same structure serves the per-mesh bottom level (triangles in object space) and the
//! top level (instances' swept bounds); leaves call back into the owner to test primitives.
//! Every leaf owns `LEAF_SLOTS` consecutive slots of the primitive order, so an owner can keep
//! its primitives in leaf order, in fixed-size groups that it tests a whole leaf at a time.
//!
//! Build: a binary tree by SAH (binned over all three centroid axes, 32 bins for large nodes and
//! 16 below; an exact sweep for nodes of at most 16 primitives; plus a split of the largest boxes
//! from the rest, which keeps big triangles such as walls near the root), then collapsed greedily
//! (largest surface area first) into nodes of up to `WIDTH` children, the largest box in the
//! first lane. Each node stores its children's boxes as a structure of arrays, so one visit tests
//! all of them with the same arithmetic lane by lane: one 8-wide AVX test on machines with AVX2
//! (`Isa`), two 4-wide SSE halves elsewhere, bit for bit alike. Eight children rather than four
//! halve the node visits per ray in the Cornell box (3.6 to 1.9), for fewer instructions per
//! visit with AVX2 (40, against 45 for four children in SSE). Closest-hit queries visit the
//! children hit nearest entry first; the others wait on a stack with their entry distance and are
//! skipped once a closer hit is known. Occlusion queries visit them largest first. The build is
//! deterministic (ties are broken by primitive index).

use std::mem::MaybeUninit;

use super::isa::Isa;
use crate::math::{Aabb, Vec3};

/// SAH bins per axis: more for large nodes, where a split decides most.
const BINS_LARGE: usize = 32;
const BINS_SMALL: usize = 16;
const LARGE_NODE: usize = 1024;
/// Nodes with at most this many primitives get an exact SAH sweep instead of bins.
const SWEEP: usize = 16;
/// Primitives per leaf at most, and the slots in `Bvh::order` each leaf owns.
pub const LEAF_SLOTS: usize = 4;
/// Children per interior node.
pub const WIDTH: usize = 8;
/// An unused slot in `Bvh::order`.
pub const EMPTY_SLOT: u32 = u32::MAX;
const TRAVERSAL_COST: f32 = 1.0;
const INTERSECT_COST: f32 = 1.0;
/// For leaves tested as a group (`Bvh::build_grouped`, as `tri4` does): the cost of each
/// primitive after the first, relative to `INTERSECT_COST`, since the lanes run together.
/// Measured on the bench meshes and the Cornell box: 0.3 groups the box's walls with small
/// triangles, 0.7 leaves leaves half empty (twice the groups on the terrain), both slower than 0.5.
const GROUPED_EXTRA_COST: f32 = 0.5;
/// Size classes for the large-versus-small split: class c holds boxes whose area is in
/// [2^-(c+1), 2^-c) of the node's (the last class holds everything smaller).
const SIZE_CLASSES: usize = 10;
/// Below this binary depth splits follow the SAH; deeper ones split at the median, which
/// bounds the binary depth by `SAH_DEPTH + 32` and so the traversal stack (see `STACK`).
const SAH_DEPTH: usize = 48;
/// Traversal stack entries: at most WIDTH − 1 per level on the current path, and a wide path has
/// no more interior nodes than the binary one (≤ SAH_DEPTH + 32).
const STACK: usize = (WIDTH - 1) * (SAH_DEPTH + 32) + WIDTH;
/// Far-bound scale 1 + 2γ3, so a ray grazing a box face is not lost to rounding (pbrt).
const FAR_SCALE: f32 = 1.000_000_4;

/// The children of an interior node.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct BvhNode {
    /// Child boxes, structure of arrays: rows min x, max x, min y, max y, min z, max z; one lane
    /// per child. Unused lanes hold an empty box.
    pub bounds: [[f32; WIDTH]; 6],
    /// Interior child: index of its node. Leaf child: index of its first slot in `order` (a
    /// multiple of `LEAF_SLOTS`).
    pub child: [u32; WIDTH],
    /// 0 for an interior child, else the number of primitives in the leaf.
    pub count: [u8; WIDTH],
    /// Bit i set when lane i holds a child.
    pub valid: u8,
}

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// Wide nodes; node 0 is the root (it may hold a single leaf).
    pub nodes: Vec<BvhNode>,
    /// Primitive indices in leaf order, `LEAF_SLOTS` slots per leaf; the slots after a leaf's
    /// primitives hold `EMPTY_SLOT`.
    pub order: Vec<u32>,
    /// Union of all primitive boxes.
    root_bounds: Aabb,
}

/// Binary build node.
struct BinNode {
    bounds: Aabb,
    /// Interior: left and right child. Leaf: first primitive in `order` and count.
    a: u32,
    b: u32,
    leaf: bool,
}

#[derive(Clone, Copy)]
struct Entry {
    child: u32,
    count: u32,
    tn: f32,
}

impl Bvh {
    /// A BVH whose leaves' primitives are tested one at a time (`traverse`).
    pub fn build(boxes: &[Aabb]) -> Bvh {
        Bvh::build_with(boxes, INTERSECT_COST)
    }

    /// A BVH whose leaves are tested as a whole (`traverse_leaves`, as `tri4` does), which
    /// makes fuller leaves pay.
    pub fn build_grouped(boxes: &[Aabb]) -> Bvh {
        Bvh::build_with(boxes, INTERSECT_COST * GROUPED_EXTRA_COST)
    }

    /// `extra_cost`: the SAH cost of each primitive in a leaf after the first.
    fn build_with(boxes: &[Aabb], extra_cost: f32) -> Bvh {
        let mut bvh = Bvh { nodes: Vec::new(), order: Vec::with_capacity(boxes.len()), root_bounds: Aabb::EMPTY };
        if boxes.is_empty() {
            return bvh;
        }
        // A NaN bound would be ignored by `Aabb::union` (f32::min/max); make that explicit so
        // every union below is NaN-free: a NaN min is +∞, a NaN max −∞.
        let lane = |v: f32, nan: f32| if v.is_nan() { nan } else { v };
        let (inf, ninf) = (f32::INFINITY, f32::NEG_INFINITY);
        let mut items: Vec<Item> = boxes
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let c = b.center();
                let mut b = Bounds {
                    min: V4([lane(b.min.x, inf), lane(b.min.y, inf), lane(b.min.z, inf), 0.0]),
                    max: V4([lane(b.max.x, ninf), lane(b.max.y, ninf), lane(b.max.z, ninf), 0.0]),
                };
                b.max.0[3] = b.area();
                Item { b, c: V4([c.x, c.y, c.z, f32::from_bits(i as u32)]) }
            })
            .collect();
        let (bounds, cb) = bounds_of(&items);
        bvh.root_bounds = bounds.aabb();
        let mut bin = Vec::with_capacity(2 * boxes.len());
        Builder { nodes: &mut bin, order: &mut bvh.order, extra_cost }.build(&mut items, bounds, cb, 0);
        bvh.nodes.reserve(bin.len() / 3 + 1);
        let root = &bin[0];
        if root.leaf {
            let mut node = empty_node();
            set_lane(&mut node, 0, &root.bounds, root.a, root.b as u8);
            bvh.nodes.push(node);
        } else {
            bvh.collapse(&bin, 0);
        }
        bvh
    }

    /// Appends the wide node for binary interior node `b` (and its subtree); returns its index.
    fn collapse(&mut self, bin: &[BinNode], b: usize) -> u32 {
        let mut kids = [0u32; WIDTH];
        kids[0] = bin[b].a;
        kids[1] = bin[b].b;
        let mut n = 2;
        while n < WIDTH {
            // Open the interior child with the largest surface area.
            let mut best: Option<(usize, f32)> = None;
            for (i, &k) in kids[..n].iter().enumerate() {
                let c = &bin[k as usize];
                if !c.leaf {
                    let a = c.bounds.surface_area();
                    if best.is_none_or(|(_, ba)| a > ba) {
                        best = Some((i, a));
                    }
                }
            }
            let Some((i, _)) = best else { break };
            let c = &bin[kids[i] as usize];
            kids[i] = c.a;
            kids[n] = c.b;
            n += 1;
        }
        // Largest box in lane 0: occlusion queries visit the lanes in order, and a large box is
        // the likeliest to hold a blocker (the walls of a room). Closest-hit queries sort the
        // lanes by distance; among equal distances they, too, take the largest box first.
        kids[..n].sort_by(|&a, &b| bin[b as usize].bounds.surface_area().total_cmp(&bin[a as usize].bounds.surface_area()));
        let index = self.nodes.len();
        self.nodes.push(empty_node());
        for (lane, &k) in kids[..n].iter().enumerate() {
            let c = &bin[k as usize];
            let (child, count) = if c.leaf { (c.a, c.b as u8) } else { (self.collapse(bin, k as usize), 0) };
            set_lane(&mut self.nodes[index], lane, &c.bounds, child, count);
        }
        index as u32
    }

    pub fn bounds(&self) -> Aabb {
        self.root_bounds
    }

    /// Whether it holds no primitives.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Visits the primitives of the leaves front to back along the ray (see `traverse_leaves`);
    /// `leaf(prim, t_max) -> new t_max`.
    #[inline]
    pub fn traverse(&self, o: Vec3, d: Vec3, t_max: f32, mut leaf: impl FnMut(u32, f32) -> f32) -> f32 {
        self.traverse_leaves(Isa::BASELINE, o, d, t_max, |first, count, mut t_max| {
            for &prim in &self.order[first as usize..(first + count) as usize] {
                t_max = leaf(prim, t_max);
                if t_max < 0.0 {
                    break;
                }
            }
            t_max
        })
    }

    /// Visits leaves front to back along the ray. `leaf(first, count, t_max) -> new t_max` gets
    /// the leaf's first slot in `order` and its number of primitives; it may shorten the ray, and
    /// returning a negative value stops traversal at once (for occlusion queries).
    ///
    /// A leaf is visited when its box, and every box above it, passes the slab test against the
    /// current `[0, t_max]` with the far bound scaled by 1 + 2γ3; a ray lying in a box's face
    /// plane (0 · ∞ in the slab test) counts as inside that slab.
    ///
    /// Node tests run on `isa`. Always inlined, so that the rest is compiled for the
    /// instruction set of its caller (`tri4::PackedBvh`'s queries).
    #[inline(always)]
    pub fn traverse_leaves(&self, isa: Isa, o: Vec3, d: Vec3, t_max: f32, leaf: impl FnMut(u32, u32, f32) -> f32) -> f32 {
        self.walk::<true>(isa, o, d, t_max, leaf)
    }

    /// As `traverse_leaves`, but children are visited in lane order (largest box first) rather
    /// than nearest first: for occlusion queries, whose answer does not depend on the order,
    /// sorting by distance costs more than it saves (5% of the occlusion instructions in the
    /// Cornell box), while large boxes first find a blocker sooner: 1.4× the occlusion queries per
    /// second on incoherent unbounded rays in the Cornell box, 1.7× in the chess scene, than the
    /// lane order the collapse happens to leave (renders gain ~1 %: most of their shadow rays
    /// reach the light, and an unblocked ray visits every box it crosses in any order).
    #[inline(always)]
    pub fn traverse_leaves_any(&self, isa: Isa, o: Vec3, d: Vec3, t_max: f32, leaf: impl FnMut(u32, u32, f32) -> f32) -> f32 {
        self.walk::<false>(isa, o, d, t_max, leaf)
    }

    /// The traversal, with children in nearest-first order or in lane order.
    #[inline(always)]
    fn walk<const ORDERED: bool>(&self, isa: Isa, o: Vec3, d: Vec3, mut t_max: f32, mut leaf: impl FnMut(u32, u32, f32) -> f32) -> f32 {
        if self.nodes.is_empty() {
            return t_max;
        }
        let ray = PreRay::new(o, d);
        // The box tests' bound and the reach of waiting children, updated when t_max changes.
        let mut t_box = clean(t_max);
        let mut reach = t_box * FAR_SCALE;
        let mut stack = [const { MaybeUninit::<Entry>::uninit() }; STACK];
        let mut sp = 0usize;
        let mut cur = Entry { child: 0, count: 0, tn: 0.0 };
        'visit: loop {
            if cur.count == 0 {
                let node = &self.nodes[cur.child as usize];
                let (mask, tn) = ray.hit(isa, node, t_box);
                let mut mask = mask & node.valid as u32;
                if mask != 0 {
                    let entry = |lane: u32| {
                        let l = lane as usize % WIDTH;
                        Entry { child: node.child[l], count: node.count[l] as u32, tn: tn[l] }
                    };
                    let first = entry(mask.trailing_zeros());
                    mask &= mask - 1;
                    if mask == 0 {
                        cur = first;
                        continue 'visit;
                    }
                    if !ORDERED {
                        // Pushed from the last lane down, so they are popped in lane order.
                        while mask != 0 {
                            let last = 31 - mask.leading_zeros();
                            stack[sp].write(entry(last));
                            sp += 1;
                            mask &= !(1 << last);
                        }
                        cur = first;
                        continue 'visit;
                    }
                    let second = entry(mask.trailing_zeros());
                    mask &= mask - 1;
                    // Among equal entry distances the lower lane goes first.
                    let (near, far) = if second.tn < first.tn { (second, first) } else { (first, second) };
                    if mask == 0 {
                        stack[sp].write(far);
                        sp += 1;
                        cur = near;
                        continue 'visit;
                    }
                    // Three or more: sort them onto the stack, nearest on top, and visit that one.
                    let base = sp;
                    stack[sp].write(far);
                    stack[sp + 1].write(near);
                    sp += 2;
                    while mask != 0 {
                        let e = entry(mask.trailing_zeros());
                        mask &= mask - 1;
                        let mut j = sp;
                        // SAFETY: entries base..sp were written just above.
                        while j > base && unsafe { stack[j - 1].assume_init_ref() }.tn <= e.tn {
                            stack[j] = stack[j - 1];
                            j -= 1;
                        }
                        stack[j].write(e);
                        sp += 1;
                    }
                    sp -= 1;
                    // SAFETY: as above.
                    cur = unsafe { stack[sp].assume_init() };
                    continue 'visit;
                }
            } else {
                t_max = leaf(cur.child, cur.count, t_max);
                if t_max < 0.0 {
                    return t_max;
                }
                t_box = clean(t_max);
                reach = t_box * FAR_SCALE;
            }
            // Pop the nearest waiting child whose entry is still within reach.
            loop {
                if sp == 0 {
                    return t_max;
                }
                sp -= 1;
                // SAFETY: entries 0..sp (before the decrement) were all written by pushes above.
                let e = unsafe { stack[sp].assume_init() };
                // The box passed `tn <= min(far, t_max_then) * FAR_SCALE` when pushed; with the
                // current t_max that test is exactly this one.
                if e.tn <= reach {
                    cur = e;
                    continue 'visit;
                }
            }
        }
    }
}

/// The ray's t_max for the box test: a NaN counts as unbounded (as `f32::min` did before).
#[inline(always)]
fn clean(t_max: f32) -> f32 {
    if t_max.is_nan() {
        f32::INFINITY
    } else {
        t_max
    }
}

fn empty_node() -> BvhNode {
    let (lo, hi) = (f32::INFINITY, f32::NEG_INFINITY);
    BvhNode { bounds: [[lo; WIDTH], [hi; WIDTH], [lo; WIDTH], [hi; WIDTH], [lo; WIDTH], [hi; WIDTH]], child: [0; WIDTH], count: [0; WIDTH], valid: 0 }
}

/// Stores a child box in a lane. An inverted axis (min > max, as in an empty box) is stored
/// swapped: the slab test with min and max taken per axis (`t0.min(t1)`, `t0.max(t1)`) does not
/// tell them apart, so an empty box still passes it as before, while the lane test assumes
/// min ≤ max.
fn set_lane(node: &mut BvhNode, lane: usize, b: &Aabb, child: u32, count: u8) {
    for axis in 0..3 {
        let (lo, hi) = (b.min[axis], b.max[axis]);
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        node.bounds[2 * axis][lane] = lo;
        node.bounds[2 * axis + 1][lane] = hi;
    }
    node.child[lane] = child;
    node.count[lane] = count;
    node.valid |= 1 << lane;
}

/// A ray prepared for slab tests: origin, inverse direction, and which row (min or max) is the
/// near plane on each axis.
struct PreRay {
    o: [f32; 3],
    inv: [f32; 3],
    neg: [bool; 3],
}

impl PreRay {
    #[inline(always)]
    fn new(o: Vec3, d: Vec3) -> PreRay {
        let inv = [1.0 / d.x, 1.0 / d.y, 1.0 / d.z];
        PreRay { o: o.to_array(), inv, neg: [inv[0] < 0.0, inv[1] < 0.0, inv[2] < 0.0] }
    }

    /// Slab test of the child boxes against [0, t_max]: bit i of the mask is set when lane i
    /// is hit; the array holds each lane's entry distance (clamped to 0).
    ///
    /// The near plane of each axis is chosen by the sign of the inverse direction, so per lane
    /// this computes exactly `(min - o) * inv` and `(max - o) * inv` and takes the smaller as the
    /// entry, as `t0.min(t1)` would. A NaN (a ray in a face plane, 0 · ∞) drops out of the
    /// max/min chains: `if x > acc { x } else { acc }` keeps `acc` when `x` is NaN.
    #[inline(always)]
    fn hit(&self, isa: Isa, node: &BvhNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        #[cfg(target_arch = "x86_64")]
        if isa.avx2() {
            // SAFETY: the machine has AVX2.
            return unsafe { self.hit_avx2(node, t_max) };
        }
        let _ = isa;
        self.hit_portable(node, t_max)
    }

    #[inline(always)]
    fn hit_portable(&self, node: &BvhNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        let b = &node.bounds;
        let [nx, ny, nz] = self.neg;
        let (near_x, far_x) = (&b[nx as usize], &b[1 - nx as usize]);
        let (near_y, far_y) = (&b[2 + ny as usize], &b[3 - ny as usize]);
        let (near_z, far_z) = (&b[4 + nz as usize], &b[5 - nz as usize]);
        let [ox, oy, oz] = self.o;
        let [ix, iy, iz] = self.inv;
        let mut tn = [0.0f32; WIDTH];
        let mut hit = [false; WIDTH];
        for i in 0..WIDTH {
            let n_x = (near_x[i] - ox) * ix;
            let n_y = (near_y[i] - oy) * iy;
            let n_z = (near_z[i] - oz) * iz;
            let f_x = (far_x[i] - ox) * ix;
            let f_y = (far_y[i] - oy) * iy;
            let f_z = (far_z[i] - oz) * iz;
            let n = if n_z > 0.0 { n_z } else { 0.0 };
            let n = if n_y > n { n_y } else { n };
            let n = if n_x > n { n_x } else { n };
            let f = if f_z < t_max { f_z } else { t_max };
            let f = if f_y < f { f_y } else { f };
            let f = if f_x < f { f_x } else { f };
            tn[i] = n;
            hit[i] = n <= f * FAR_SCALE;
        }
        // The eight flags as bytes of one word, gathered into its top byte by one multiply (lane i
        // lands on bit 56 + i; no two partial products meet there). Shifting and or-ing them
        // compiles to a dozen instructions instead.
        const _: () = assert!(WIDTH == 8);
        let flags = u64::from_le_bytes(hit.map(u8::from));
        ((flags.wrapping_mul(0x0102_0408_1020_4080) >> 56) as u32, tn)
    }

    /// `hit_portable` in AVX intrinsics, for its mask in one instruction: the same operations
    /// lane for lane (`maxps(a, b)` is `if a > b { a } else { b }`, `minps` likewise, and the
    /// ordered `<=` is false on NaN as Rust's is), so bit for bit the same answer.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn hit_avx2(&self, node: &BvhNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        use std::arch::x86_64::*;
        let b = &node.bounds;
        let [nx, ny, nz] = self.neg.map(usize::from);
        let row = |r: usize| unsafe { _mm256_loadu_ps(b[r].as_ptr()) };
        let [ox, oy, oz] = self.o.map(|v| unsafe { _mm256_set1_ps(v) });
        let [ix, iy, iz] = self.inv.map(|v| unsafe { _mm256_set1_ps(v) });
        let slab = |r: usize, o: __m256, inv: __m256| unsafe { _mm256_mul_ps(_mm256_sub_ps(row(r), o), inv) };
        let (n_x, n_y, n_z) = (slab(nx, ox, ix), slab(2 + ny, oy, iy), slab(4 + nz, oz, iz));
        let (f_x, f_y, f_z) = (slab(1 - nx, ox, ix), slab(3 - ny, oy, iy), slab(5 - nz, oz, iz));
        let n = _mm256_max_ps(n_z, _mm256_setzero_ps());
        let n = _mm256_max_ps(n_y, n);
        let n = _mm256_max_ps(n_x, n);
        let f = _mm256_min_ps(f_z, _mm256_set1_ps(t_max));
        let f = _mm256_min_ps(f_y, f);
        let f = _mm256_min_ps(f_x, f);
        let hit = _mm256_cmp_ps::<_CMP_LE_OQ>(n, _mm256_mul_ps(f, _mm256_set1_ps(FAR_SCALE)));
        let mut tn = [0.0f32; WIDTH];
        _mm256_storeu_ps(tn.as_mut_ptr(), n);
        (_mm256_movemask_ps(hit) as u32, tn)
    }
}

/// Four floats in a 16-byte lane group, with min/max spelled so that they compile to one SIMD
/// instruction: `min(a, b)` is `if a < b { a } else { b }` per lane, so a NaN in `a` yields `b`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct V4([f32; 4]);

impl V4 {
    #[inline(always)]
    fn min(self, o: V4) -> V4 {
        let (a, b) = (self.0, o.0);
        V4([
            if a[0] < b[0] { a[0] } else { b[0] },
            if a[1] < b[1] { a[1] } else { b[1] },
            if a[2] < b[2] { a[2] } else { b[2] },
            if a[3] < b[3] { a[3] } else { b[3] },
        ])
    }
    #[inline(always)]
    fn max(self, o: V4) -> V4 {
        let (a, b) = (self.0, o.0);
        V4([
            if a[0] > b[0] { a[0] } else { b[0] },
            if a[1] > b[1] { a[1] } else { b[1] },
            if a[2] > b[2] { a[2] } else { b[2] },
            if a[3] > b[3] { a[3] } else { b[3] },
        ])
    }
}

/// A box during the build. Its lanes never hold NaN (see `Builder::build`), so unions are exact
/// and independent of order.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    min: V4,
    max: V4,
}

impl Bounds {
    const EMPTY: Bounds = Bounds { min: V4([f32::INFINITY; 4]), max: V4([f32::NEG_INFINITY; 4]) };

    #[inline(always)]
    fn union(self, o: Bounds) -> Bounds {
        Bounds { min: self.min.min(o.min), max: self.max.max(o.max) }
    }
    /// Grows by a centroid; a NaN centroid lane is ignored.
    #[inline(always)]
    fn grow(self, c: V4) -> Bounds {
        Bounds { min: c.min(self.min), max: c.max(self.max) }
    }
    /// `Aabb::surface_area` of the xyz lanes.
    #[inline(always)]
    fn area(&self) -> f32 {
        let (lo, hi) = (self.min.0, self.max.0);
        if lo[0] > hi[0] {
            return 0.0;
        }
        let e = [(hi[0] - lo[0]).max(0.0), (hi[1] - lo[1]).max(0.0), (hi[2] - lo[2]).max(0.0)];
        2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])
    }
    fn aabb(&self) -> Aabb {
        let (lo, hi) = (self.min.0, self.max.0);
        Aabb { min: Vec3::new(lo[0], lo[1], lo[2]), max: Vec3::new(hi[0], hi[1], hi[2]) }
    }
}

/// A primitive during the build: its box and centroid. Lane 3 of the centroid holds the index's
/// bits, lane 3 of the box's max its surface area (lane 3 means nothing in a union).
#[derive(Clone, Copy, Debug)]
struct Item {
    b: Bounds,
    c: V4,
}

impl Item {
    #[inline(always)]
    fn index(&self) -> u32 {
        self.c.0[3].to_bits()
    }
    #[inline(always)]
    fn area(&self) -> f32 {
        self.b.max.0[3]
    }
}

struct Builder<'a> {
    nodes: &'a mut Vec<BinNode>,
    order: &'a mut Vec<u32>,
    extra_cost: f32,
}

impl Builder<'_> {
    fn leaf(&mut self, node: usize, items: &[Item]) -> u32 {
        let first = self.order.len() as u32;
        self.order.extend(items.iter().map(Item::index));
        self.order.resize(first as usize + LEAF_SLOTS, EMPTY_SLOT);
        let nd = &mut self.nodes[node];
        nd.a = first;
        nd.b = items.len() as u32;
        nd.leaf = true;
        node as u32
    }

    /// Builds the subtree over `items`, whose boxes' union is `bounds` and centroids' is `cb`.
    fn build(&mut self, items: &mut [Item], bounds: Bounds, cb: Bounds, depth: usize) -> u32 {
        let node = self.nodes.len();
        self.nodes.push(BinNode { bounds: bounds.aabb(), a: 0, b: 0, leaf: false });
        let n = items.len();
        if n <= 1 {
            return self.leaf(node, items);
        }
        let ext = cb.aabb().extent();
        let widest = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let (mid, lb, rb) = if ext[widest] <= 0.0 {
            if n <= LEAF_SLOTS {
                return self.leaf(node, items);
            }
            mid_split(items, widest)
        } else if depth >= SAH_DEPTH {
            mid_split(items, widest)
        } else {
            let best =
                if n <= SWEEP { sweep_sah(items, &ext, bounds.area()) } else { binned_sah(items, &cb, &ext, bounds.area()) };
            let split_cost = TRAVERSAL_COST + INTERSECT_COST * best.cost / bounds.area().max(1e-30);
            let leaf_cost = INTERSECT_COST + self.extra_cost * (n as f32 - 1.0);
            if n <= LEAF_SLOTS && leaf_cost <= split_cost {
                return self.leaf(node, items);
            }
            match best.apply(items, &cb) {
                Some(s) => s,
                None => mid_split(items, widest),
            }
        };
        let (left, right) = items.split_at_mut(mid);
        let a = self.build(left, lb.0, lb.1, depth + 1);
        let b = self.build(right, rb.0, rb.1, depth + 1);
        self.nodes[node].a = a;
        self.nodes[node].b = b;
        node as u32
    }
}

type Split = (usize, (Bounds, Bounds), (Bounds, Bounds));

fn bounds_of(items: &[Item]) -> (Bounds, Bounds) {
    items.iter().fold((Bounds::EMPTY, Bounds::EMPTY), |(b, c), it| (b.union(it.b), c.grow(it.c)))
}

fn mid_split(items: &mut [Item], axis: usize) -> Split {
    let m = items.len() / 2;
    items.select_nth_unstable_by(m, |a, b| a.c.0[axis].total_cmp(&b.c.0[axis]).then(a.index().cmp(&b.index())));
    (m, bounds_of(&items[..m]), bounds_of(&items[m..]))
}

/// The cheapest split found: SAH cost (unnormalised), axis, and where.
struct Best {
    cost: f32,
    axis: usize,
    how: How,
}

enum How {
    /// Items whose centroid falls in bin ≤ `last` of `bins` over the centroid box go left.
    Bins { bins: usize, last: usize },
    /// Sorted by centroid on the axis (ties by index), the first `count` go left.
    Sorted { count: usize },
    /// Items whose box area is in size class ≤ `last` (the largest ones) go left.
    Size { inv_area: f32, last: usize },
}

/// The size class of a box of `area` in a node of area `1 / inv_area`, from the exponent of the
/// ratio (≤ 1): 0 for [1/2, 1], 1 for [1/4, 1/2), and so on.
#[inline(always)]
fn size_class(area: f32, inv_area: f32) -> usize {
    let e = ((area * inv_area).to_bits() >> 23) & 0xff;
    (127u32.saturating_sub(e) as usize).min(SIZE_CLASSES - 1)
}

impl Best {
    fn apply(&self, items: &mut [Item], cb: &Bounds) -> Option<Split> {
        if !self.cost.is_finite() {
            return None;
        }
        let axis = self.axis;
        match self.how {
            How::Bins { bins, last } => {
                let (lo, scale) = bin_params(cb, axis, bins);
                partition(items, |it| bin_index(it.c.0[axis], lo, scale, bins) <= last)
            }
            How::Size { inv_area, last } => partition(items, |it| size_class(it.area(), inv_area) <= last),
            How::Sorted { count } => {
                items.sort_unstable_by(|a, b| a.c.0[axis].total_cmp(&b.c.0[axis]).then(a.index().cmp(&b.index())));
                Some((count, bounds_of(&items[..count]), bounds_of(&items[count..])))
            }
        }
    }
}

/// Moves the items that satisfy `left` to the front; `None` when that leaves a side empty.
fn partition(items: &mut [Item], left: impl Fn(&Item) -> bool) -> Option<Split> {
    let n = items.len();
    let mut l = (Bounds::EMPTY, Bounds::EMPTY);
    let mut r = (Bounds::EMPTY, Bounds::EMPTY);
    let (mut i, mut j) = (0, n);
    while i < j {
        let it = items[i];
        if left(&it) {
            l = (l.0.union(it.b), l.1.grow(it.c));
            i += 1;
        } else {
            r = (r.0.union(it.b), r.1.grow(it.c));
            j -= 1;
            items.swap(i, j);
        }
    }
    if i == 0 || i == n {
        return None;
    }
    Some((i, l, r))
}

#[inline(always)]
fn bin_params(cb: &Bounds, axis: usize, bins: usize) -> (f32, f32) {
    let lo = cb.min.0[axis];
    let ext = (cb.max.0[axis] - lo).max(0.0);
    (lo, bins as f32 / ext)
}

#[inline(always)]
fn bin_index(c: f32, lo: f32, scale: f32, bins: usize) -> usize {
    (((c - lo) * scale) as usize).min(bins - 1)
}

fn binned_sah(items: &[Item], cb: &Bounds, ext: &Vec3, node_area: f32) -> Best {
    let n = items.len();
    let bins = if n >= LARGE_NODE { BINS_LARGE } else { BINS_SMALL };
    let mut best = Best { cost: f32::INFINITY, axis: 0, how: How::Bins { bins, last: 0 } };
    let mut bin_b = [[Bounds::EMPTY; BINS_LARGE]; 3];
    let mut bin_n = [[0u32; BINS_LARGE]; 3];
    let p: [(f32, f32); 3] = std::array::from_fn(|a| if ext[a] > 0.0 { bin_params(cb, a, bins) } else { (0.0, 0.0) });
    for it in items {
        for a in 0..3 {
            let i = bin_index(it.c.0[a], p[a].0, p[a].1, bins);
            bin_n[a][i] += 1;
            bin_b[a][i] = bin_b[a][i].union(it.b);
        }
    }
    size_sah(items, node_area, &mut best);
    for a in 0..3 {
        if ext[a] <= 0.0 {
            continue;
        }
        let (bb, bc) = (&bin_b[a], &bin_n[a]);
        let mut right_cost = [0.0f32; BINS_LARGE];
        let mut acc = Bounds::EMPTY;
        let mut cnt = 0u32;
        for i in (1..bins).rev() {
            acc = acc.union(bb[i]);
            cnt += bc[i];
            right_cost[i] = acc.area() * cnt as f32;
        }
        let mut acc = Bounds::EMPTY;
        let mut cnt = 0u32;
        for i in 0..bins - 1 {
            acc = acc.union(bb[i]);
            cnt += bc[i];
            if cnt == 0 || cnt as usize == n {
                continue;
            }
            let cost = acc.area() * cnt as f32 + right_cost[i + 1];
            if cost < best.cost {
                best = Best { cost, axis: a, how: How::Bins { bins, last: i } };
            }
        }
    }
    best
}

/// Splits the largest boxes from the rest: binned by size class (area relative to the node's).
fn size_sah(items: &[Item], node_area: f32, best: &mut Best) {
    let n = items.len();
    let inv_area = 1.0 / node_area;
    let mut size_b = [Bounds::EMPTY; SIZE_CLASSES];
    let mut size_n = [0u32; SIZE_CLASSES];
    for it in items {
        let c = size_class(it.area(), inv_area);
        size_n[c] += 1;
        size_b[c] = size_b[c].union(it.b);
    }
    let mut right_cost = [0.0f32; SIZE_CLASSES];
    let mut acc = Bounds::EMPTY;
    let mut cnt = 0u32;
    for i in (1..SIZE_CLASSES).rev() {
        acc = acc.union(size_b[i]);
        cnt += size_n[i];
        right_cost[i] = acc.area() * cnt as f32;
    }
    let mut acc = Bounds::EMPTY;
    let mut cnt = 0u32;
    for i in 0..SIZE_CLASSES - 1 {
        acc = acc.union(size_b[i]);
        cnt += size_n[i];
        if cnt == 0 || cnt as usize == n {
            continue;
        }
        let cost = acc.area() * cnt as f32 + right_cost[i + 1];
        if cost < best.cost {
            *best = Best { cost, axis: 3, how: How::Size { inv_area, last: i } };
        }
    }
}

/// Exact SAH over every split of the centroid-sorted items on each axis (small nodes).
fn sweep_sah(items: &[Item], ext: &Vec3, node_area: f32) -> Best {
    let n = items.len();
    let mut best = Best { cost: f32::INFINITY, axis: 0, how: How::Sorted { count: 0 } };
    let mut idx = [0u8; SWEEP];
    let mut right_cost = [0.0f32; SWEEP];
    for a in 0..3 {
        if ext[a] <= 0.0 {
            continue;
        }
        for (i, x) in idx[..n].iter_mut().enumerate() {
            *x = i as u8;
        }
        idx[..n].sort_unstable_by(|&x, &y| {
            let (p, q) = (&items[x as usize], &items[y as usize]);
            p.c.0[a].total_cmp(&q.c.0[a]).then(p.index().cmp(&q.index()))
        });
        let mut acc = Bounds::EMPTY;
        for i in (1..n).rev() {
            acc = acc.union(items[idx[i] as usize].b);
            right_cost[i] = acc.area() * (n - i) as f32;
        }
        let mut acc = Bounds::EMPTY;
        for i in 0..n - 1 {
            acc = acc.union(items[idx[i] as usize].b);
            let cost = acc.area() * (i + 1) as f32 + right_cost[i + 1];
            if cost < best.cost {
                best = Best { cost, axis: a, how: How::Sorted { count: i + 1 } };
            }
        }
    }
    size_sah(items, node_area, &mut best);
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: every box hit by the plain slab test (pbrt's far-bound scaling).
    fn slab(b: &Aabb, o: Vec3, d: Vec3, t_max: f32) -> bool {
        let inv = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let t0 = (b.min - o) * inv;
        let t1 = (b.max - o) * inv;
        let tn = t0.min(t1).max_element().max(0.0);
        let tf = t0.max(t1).min_element().min(t_max) * FAR_SCALE;
        tn <= tf
    }

    struct Rng(u64);
    impl Rng {
        fn f(&mut self) -> f32 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 40) as u32) as f32 / (1u32 << 24) as f32
        }
        fn v(&mut self, s: f32) -> Vec3 {
            Vec3::new(self.f() * 2.0 - 1.0, self.f() * 2.0 - 1.0, self.f() * 2.0 - 1.0) * s
        }
    }

    /// The primitives in `order`, sorted.
    fn prims(bvh: &Bvh) -> Vec<u32> {
        let mut p: Vec<u32> = bvh.order.iter().copied().filter(|&p| p != EMPTY_SLOT).collect();
        p.sort();
        p
    }

    fn random_boxes(n: usize, rng: &mut Rng) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let c = rng.v(10.0);
                // Some flat boxes (axis-aligned triangles) and some duplicates.
                let mut e = rng.v(0.5).abs();
                if i % 7 == 0 {
                    e.y = 0.0;
                }
                let c = if i % 11 == 0 { Vec3::new(1.0, 2.0, 3.0) } else { c };
                Aabb { min: c - e, max: c + e }
            })
            .collect()
    }

    /// The AVX2 node test answers bit for bit as the portable one, for ordinary and non-finite
    /// boxes, rays and t_max.
    #[test]
    fn node_tests_agree_on_every_isa() {
        let isa = Isa::detect();
        if !isa.avx2() {
            return;
        }
        let mut rng = Rng(19);
        fn special(rng: &mut Rng, x: f32) -> f32 {
            let specials = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1e-30, 1e30];
            if rng.f() < 0.05 {
                specials[(rng.f() * 7.0) as usize % 7]
            } else {
                x
            }
        }
        let vec = |rng: &mut Rng, v: Vec3| Vec3::new(special(rng, v.x), special(rng, v.y), special(rng, v.z));
        let mut hits = 0;
        for _ in 0..20000 {
            let mut node = empty_node();
            for lane in 0..WIDTH {
                if rng.f() < 0.9 {
                    let (c, e) = (rng.v(2.0), rng.v(1.0).abs());
                    set_lane(&mut node, lane, &Aabb { min: c - e, max: c + e }, 0, 1);
                }
                for row in node.bounds.iter_mut() {
                    row[lane] = special(&mut rng, row[lane]);
                }
            }
            // From outside, towards the boxes.
            let (o, target) = (rng.v(6.0), rng.v(2.0));
            let (o, d) = (vec(&mut rng, o), vec(&mut rng, target - o));
            let t = rng.f() * 20.0;
            let t_max = clean(special(&mut rng, t));
            let ray = PreRay::new(o, d);
            let (pm, pt) = ray.hit_portable(&node, t_max);
            // SAFETY: the machine has AVX2.
            let (am, at) = unsafe { ray.hit_avx2(&node, t_max) };
            assert_eq!((pm, pt.map(f32::to_bits)), (am, at.map(f32::to_bits)), "{node:?} {o:?} {d:?} {t_max}");
            hits += pm.count_ones();
        }
        assert!(hits > 5000, "only {hits} boxes hit");
    }

    #[test]
    fn structure_covers_every_primitive_once() {
        let mut rng = Rng(1);
        for &n in &[0usize, 1, 2, 3, 4, 5, 17, 100, 3000] {
            let boxes = random_boxes(n, &mut rng);
            let bvh = Bvh::build(&boxes);
            assert_eq!(prims(&bvh), (0..n as u32).collect::<Vec<_>>());
            if n == 0 {
                assert!(bvh.nodes.is_empty());
                assert!(bvh.bounds().is_empty());
                continue;
            }
            let mut all = Aabb::EMPTY;
            for b in &boxes {
                all = all.union(b);
            }
            let bb = bvh.bounds();
            assert_eq!((bb.min, bb.max), (all.min, all.max));
            // Every child box holds its subtree's primitive boxes.
            fn check(bvh: &Bvh, boxes: &[Aabb], node: usize, lane_box: Aabb, leaves: &mut usize) {
                let nd = &bvh.nodes[node];
                // Valid lanes come first, largest box first.
                assert_eq!(nd.valid.trailing_ones(), nd.valid.count_ones());
                let area = |lane: usize| {
                    let b = &nd.bounds;
                    Aabb { min: Vec3::new(b[0][lane], b[2][lane], b[4][lane]), max: Vec3::new(b[1][lane], b[3][lane], b[5][lane]) }.surface_area()
                };
                for lane in 1..nd.valid.count_ones() as usize {
                    assert!(area(lane - 1) >= area(lane), "node {node}: lane {lane} larger than lane {}", lane - 1);
                }
                for lane in 0..WIDTH {
                    if nd.valid & (1 << lane) == 0 {
                        continue;
                    }
                    let b = &nd.bounds;
                    let cb = Aabb {
                        min: Vec3::new(b[0][lane], b[2][lane], b[4][lane]),
                        max: Vec3::new(b[1][lane], b[3][lane], b[5][lane]),
                    };
                    assert!(cb.min.cmpge(lane_box.min).all() && cb.max.cmple(lane_box.max).all());
                    if nd.count[lane] > 0 {
                        *leaves += nd.count[lane] as usize;
                        let (f, c) = (nd.child[lane] as usize, nd.count[lane] as usize);
                        assert_eq!(f % LEAF_SLOTS, 0);
                        for &p in &bvh.order[f..f + c] {
                            let pb = boxes[p as usize];
                            assert!(pb.min.cmpge(cb.min).all() && pb.max.cmple(cb.max).all());
                        }
                        assert!(bvh.order[f + c..f + LEAF_SLOTS].iter().all(|&p| p == EMPTY_SLOT));
                    } else {
                        check(bvh, boxes, nd.child[lane] as usize, cb, leaves);
                    }
                }
            }
            let mut leaves = 0;
            check(&bvh, &boxes, 0, bb, &mut leaves);
            assert_eq!(leaves, n);
        }
    }

    /// Occlusion queries take the larger of two sibling boxes first, wherever it is along the
    /// ray; closest-hit queries the nearer.
    #[test]
    fn occlusion_visits_larger_boxes_first() {
        // Four clusters of four small boxes along the x axis; cluster c spans 1 + c in y and z,
        // so the nearest cluster is the smallest.
        let boxes: Vec<Aabb> = (0..16)
            .map(|i| {
                let (c, k) = ((i / 4) as f32, (i % 4) as f32);
                let half = 0.5 + 0.5 * c;
                let x = 10.0 * c + 0.1 * k;
                Aabb { min: Vec3::new(x, -half, -half), max: Vec3::new(x + 0.05, half, half) }
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let cluster_order = |any: bool| {
            let mut seen = Vec::new();
            let visit = |first: u32, _: u32, t_max: f32| {
                seen.push(bvh.order[first as usize] / 4);
                t_max
            };
            let (o, d) = (Vec3::new(-1.0, 0.0, 0.0), Vec3::X);
            if any {
                bvh.traverse_leaves_any(Isa::detect(), o, d, f32::INFINITY, visit);
            } else {
                bvh.traverse_leaves(Isa::detect(), o, d, f32::INFINITY, visit);
            }
            seen.dedup();
            seen
        };
        assert_eq!(cluster_order(true), [3, 2, 1, 0]);
        assert_eq!(cluster_order(false), [0, 1, 2, 3]);
    }

    #[test]
    fn traversal_visits_every_box_the_slab_test_hits() {
        let mut rng = Rng(7);
        let boxes = random_boxes(2000, &mut rng);
        let bvh = Bvh::build(&boxes);
        for k in 0..3000 {
            let o = rng.v(12.0);
            let mut d = rng.v(1.0);
            if k % 5 == 0 {
                d[k % 3] = 0.0; // axis-parallel rays
            }
            if k % 10 == 0 {
                d[(k / 10) % 3] = -0.0;
            }
            let t_max = if k % 3 == 0 { f32::INFINITY } else { rng.f() * 20.0 };
            let mut visited = vec![false; boxes.len()];
            let r = bvh.traverse(o, d, t_max, |p, t| {
                visited[p as usize] = true;
                t
            });
            assert_eq!(r, t_max);
            for (i, b) in boxes.iter().enumerate() {
                if slab(b, o, d, t_max) {
                    assert!(visited[i], "ray {k}: box {i} hit by the slab test but not visited");
                }
            }
        }
    }

    #[test]
    fn closest_hit_with_shrinking_t_max_and_early_exit() {
        // Primitives are the boxes themselves; "hit" at the entry distance.
        let mut rng = Rng(3);
        let boxes = random_boxes(1500, &mut rng);
        let bvh = Bvh::build(&boxes);
        for _ in 0..2000 {
            let o = rng.v(12.0);
            let d = rng.v(1.0);
            let entry = |b: &Aabb| {
                let inv = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
                let t0 = (b.min - o) * inv;
                let t1 = (b.max - o) * inv;
                let tn = t0.min(t1).max_element().max(0.0);
                let tf = t0.max(t1).min_element();
                (tn <= tf).then_some(tn)
            };
            let want = boxes.iter().filter_map(entry).fold(f32::INFINITY, f32::min);
            let got = bvh.traverse(o, d, f32::INFINITY, |p, t| match entry(&boxes[p as usize]) {
                Some(h) if h < t => h,
                _ => t,
            });
            assert_eq!(got, want);
            let mut calls = 0;
            let stop = bvh.traverse(o, d, f32::INFINITY, |p, t| {
                calls += 1;
                if entry(&boxes[p as usize]).is_some() {
                    -1.0
                } else {
                    t
                }
            });
            assert_eq!(stop < 0.0, want.is_finite());
            assert!(calls <= boxes.len());
        }
    }

    #[test]
    fn nan_ray_visits_no_garbage() {
        let mut rng = Rng(5);
        let boxes = random_boxes(300, &mut rng);
        let bvh = Bvh::build(&boxes);
        let mut seen = 0;
        bvh.traverse(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 1.0), f32::INFINITY, |p, t| {
            assert!((p as usize) < boxes.len());
            seen += 1;
            t
        });
        assert!(seen <= boxes.len());
    }

    #[test]
    fn rays_in_a_face_plane_and_nan_t_max_are_conservative() {
        // A floor of flat boxes at y = 0 and one unit cube; rays exactly in their face planes.
        let mut boxes: Vec<Aabb> = (0..64)
            .map(|i| {
                let (x, z) = ((i % 8) as f32 - 4.0, (i / 8) as f32 - 4.0);
                Aabb { min: Vec3::new(x, 0.0, z), max: Vec3::new(x + 1.0, 0.0, z + 1.0) }
            })
            .collect();
        boxes.push(Aabb { min: Vec3::new(-0.5, 1.0, -0.5), max: Vec3::new(0.5, 2.0, 0.5) });
        let bvh = Bvh::build(&boxes);
        let visits = |o: Vec3, d: Vec3, t_max: f32| {
            let mut v = vec![false; boxes.len()];
            bvh.traverse(o, d, t_max, |p, t| {
                v[p as usize] = true;
                t
            });
            v
        };
        // Along the floor (d.y = ±0): every floor box on the line is visited.
        for d in [Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, -0.0, 0.0)] {
            let v = visits(Vec3::new(-10.0, 0.0, 0.5), d, f32::INFINITY);
            assert!(v[32..40].iter().all(|&hit| hit), "a floor box (z in [0, 1]) missed by a ray in its plane");
        }
        // Along the cube's top face and its edge.
        assert!(visits(Vec3::new(-3.0, 2.0, 0.0), Vec3::new(1.0, 0.0, 0.0), f32::INFINITY)[64]);
        assert!(visits(Vec3::new(-3.0, 2.0, 0.5), Vec3::new(1.0, 0.0, 0.0), f32::INFINITY)[64]);
        // A NaN t_max bounds nothing in the box test (as `f32::min` ignored it before).
        let v = visits(Vec3::new(0.0, 5.0, 0.0), Vec3::new(0.0, -1.0, 0.0), f32::NAN);
        assert!(v[64] && v[36]);
        // A box entered exactly at t_max is visited, one entered beyond it is not.
        for (o, d) in [
            (Vec3::new(0.0, 1.5, 3.0), Vec3::new(0.0, 0.0, -1.0)),
            (Vec3::new(0.0, 1.5, -3.0), Vec3::new(0.0, 0.0, 1.0)),
            (Vec3::new(3.0, 1.5, 0.1), Vec3::new(-1.0, 0.0, 0.0)),
        ] {
            assert!(visits(o, d, 2.5)[64]);
            assert!(!visits(o, d, 2.4)[64]);
        }
    }

    #[test]
    fn degenerate_boxes() {
        let mut rng = Rng(11);
        let mut boxes = random_boxes(500, &mut rng);
        for i in (0..500).step_by(13) {
            boxes[i] = Aabb::EMPTY;
        }
        for i in (5..500).step_by(17) {
            boxes[i].min.x = f32::NAN;
        }
        boxes.extend(std::iter::repeat_n(Aabb { min: Vec3::ONE, max: Vec3::ONE }, 300)); // one point, many times
        let bvh = Bvh::build(&boxes);
        assert_eq!(prims(&bvh), (0..boxes.len() as u32).collect::<Vec<_>>());
        let mut want = Aabb::EMPTY;
        for b in &boxes {
            want = want.union(b);
        }
        let got = bvh.bounds();
        assert_eq!((got.min, got.max), (want.min, want.max));
        for _ in 0..500 {
            let (o, d) = (rng.v(12.0), rng.v(1.0));
            let mut visited = vec![false; boxes.len()];
            bvh.traverse(o, d, f32::INFINITY, |p, t| {
                visited[p as usize] = true;
                t
            });
            for (i, b) in boxes.iter().enumerate() {
                // Boxes as a leaf of their own saw them (NaN bounds ignored); an inverted one
                // holds nothing that could be hit and shares its leaf's fate.
                let b = Aabb::EMPTY.union(b);
                if b.min.cmple(b.max).all() && slab(&b, o, d, f32::INFINITY) {
                    assert!(visited[i], "box {i} ({b:?}) not visited");
                }
            }
        }
        // The point boxes: a ray through the point visits all 300 of them.
        let mut n = 0;
        bvh.traverse(Vec3::new(1.0, 1.0, -5.0), Vec3::Z, f32::INFINITY, |p, t| {
            n += (p >= 500) as usize;
            t
        });
        assert_eq!(n, 300);
    }

    #[test]
    fn build_is_deterministic_and_deep_inputs_stay_within_the_stack() {
        let mut rng = Rng(9);
        let boxes = random_boxes(5000, &mut rng);
        let (a, b) = (Bvh::build(&boxes), Bvh::build(&boxes));
        assert_eq!(a.order, b.order);
        assert_eq!(a.nodes.len(), b.nodes.len());
        for (x, y) in a.nodes.iter().zip(&b.nodes) {
            assert_eq!(format!("{x:?}"), format!("{y:?}"));
        }
        // Nested boxes halving in size, which the SAH splits unevenly: the wide depth stays within
        // the bound the traversal stack is sized for, and a ray through all of them visits all.
        let boxes: Vec<Aabb> = (0..120).map(|i| Aabb { min: Vec3::ZERO, max: Vec3::splat(0.5f32.powi(i)) }).collect();
        let bvh = Bvh::build(&boxes);
        fn depth(bvh: &Bvh, node: usize) -> usize {
            let nd = &bvh.nodes[node];
            (0..WIDTH)
                .filter(|&l| nd.valid & (1 << l) != 0 && nd.count[l] == 0)
                .map(|l| depth(bvh, nd.child[l] as usize))
                .max()
                .unwrap_or(0)
                + 1
        }
        assert!(depth(&bvh, 0) <= SAH_DEPTH + 32);
        let mut n = 0;
        bvh.traverse(Vec3::new(-1.0, 0.0, 0.0), Vec3::X, f32::INFINITY, |_, t| {
            n += 1;
            t
        });
        assert_eq!(n, boxes.len());
    }

    #[test]
    fn big_boxes_are_split_from_small_ones() {
        // Six big walls around many small boxes: the walls end up near the root, so a ray that
        // hits a wall first tests few primitives.
        let mut rng = Rng(13);
        let mut boxes: Vec<Aabb> = (0..2000)
            .map(|_| {
                let c = rng.v(0.8);
                Aabb { min: c - Vec3::splat(0.01), max: c + Vec3::splat(0.01) }
            })
            .collect();
        for axis in 0..3 {
            for s in [-1.0f32, 1.0] {
                let mut min = Vec3::splat(-1.0);
                let mut max = Vec3::splat(1.0);
                min[axis] = s;
                max[axis] = s;
                boxes.push(Aabb { min, max });
            }
        }
        let bvh = Bvh::build(&boxes);
        fn leaf_depth(bvh: &Bvh, node: usize, prim: u32, d: usize) -> Option<usize> {
            let nd = &bvh.nodes[node];
            (0..WIDTH).filter(|&l| nd.valid & (1 << l) != 0).find_map(|l| {
                if nd.count[l] > 0 {
                    let f = nd.child[l] as usize;
                    bvh.order[f..f + nd.count[l] as usize].contains(&prim).then_some(d)
                } else {
                    leaf_depth(bvh, nd.child[l] as usize, prim, d + 1)
                }
            })
        }
        for wall in 2000..2006 {
            assert!(leaf_depth(&bvh, 0, wall, 0).unwrap() <= 2, "wall {wall} is deep in the tree");
        }
    }
}
