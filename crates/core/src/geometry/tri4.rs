//! Triangles in groups of four, one group per BVH leaf, tested together.
//!
//! Each group stores its triangles as a structure of arrays of what Möller–Trumbore needs (p0 and
//! the edges p1 − p0, p2 − p0), so one test runs the same arithmetic on four lanes. The lanes are
//! glam's `Vec4`, which is SSE2 on x86-64, NEON on aarch64 and scalar elsewhere: written as plain
//! arrays, the test was vectorised or not at the optimiser's whim (split into halves, or mixed
//! across x, y, z) once inlined into the traversal. A lane without a triangle holds zero edges,
//! whose determinant is 0, so it never hits.
//!
//! The arithmetic is that of `mesh::intersect_triangle`, operation for operation, so a lane
//! reports bit for bit what the scalar test reports for its triangle.
//!
//! Wider leaves (eight triangles, tested in one AVX pass) were tried with the 8-wide tree: the
//! SAH then made leaves whose boxes more rays enter (1.7 leaf tests per closest-hit ray instead
//! of 1.4 in the Cornell box), and a closest hit cost 10 to 20% more instructions whatever the
//! leaf cost given to the SAH.

use super::bvh::{Bvh, EMPTY_SLOT, LEAF_SLOTS};
use super::isa::Isa;
use super::mesh::TriangleHit;
use crate::math::{Aabb, Vec3, Vec4};
use glam::BVec4A;

// One lane of a `Vec4` per leaf slot.
const _: () = assert!(LEAF_SLOTS == 4);

/// Rows x, y, z of p0, e1 = p1 − p0 and e2 = p2 − p0; one lane per triangle.
#[derive(Clone, Copy, Debug)]
pub struct Tri4 {
    p0: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
}

/// A BVH over triangles whose leaves' triangles are packed as groups: the ray queries of a mesh
/// in object space and of the flattened static scene in world space.
#[derive(Clone, Debug, Default)]
pub struct PackedBvh {
    pub tree: Bvh,
    /// The triangles of leaf k (slots 4k .. 4k + 4 of `tree.order`).
    pub packs: Vec<Tri4>,
    /// What the queries run on (`Isa::detect` when built).
    isa: Isa,
}

impl PackedBvh {
    /// Over triangles 0..count, whose corners `vertices(i)` gives.
    pub fn build(count: usize, vertices: impl Fn(u32) -> [Vec3; 3]) -> PackedBvh {
        assert!(count < RegisterHit::MISS as usize, "{count} primitives: more than a BVH addresses");
        let boxes: Vec<Aabb> = (0..count as u32).map(|i| Aabb::from_triangle(vertices(i))).collect();
        let tree = Bvh::build_grouped(&boxes);
        let packs = pack_leaves(&tree.order, vertices);
        PackedBvh { tree, packs, isa: Isa::detect() }
    }

    /// The same structure with its queries run on `isa`.
    pub fn with_isa(mut self, isa: Isa) -> PackedBvh {
        self.isa = isa;
        self
    }

    /// Closest hit with t in (0, t_max): the triangle and the hit. Both faces are hit.
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(u32, TriangleHit)> {
        #[cfg(target_arch = "x86_64")]
        if self.isa.avx2() {
            // SAFETY: the machine has AVX2.
            return unsafe { self.intersect_avx2(o, d, t_max) }.unpack();
        }
        self.intersect_baseline(o, d, t_max).unpack()
    }

    /// Whether any triangle is hit with t in (0, t_max).
    #[inline(always)]
    pub fn occluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.isa.avx2() {
            // SAFETY: as in `intersect`.
            return unsafe { self.occluded_avx2(o, d, t_max) };
        }
        self.occluded_baseline(o, d, t_max)
    }

    // Each query compiled once per instruction set: everything they call is inlined into them, so
    // it is all encoded for that set. Not inlined into the caller, whose frame then stays small
    // (the traversal stack is 7 KiB).
    #[inline(never)]
    fn intersect_baseline(&self, o: Vec3, d: Vec3, t_max: f32) -> RegisterHit {
        RegisterHit::pack(self.intersect_with(Isa::BASELINE, o, d, t_max))
    }

    #[inline(never)]
    fn occluded_baseline(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        self.occluded_with(Isa::BASELINE, o, d, t_max)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn intersect_avx2(&self, o: Vec3, d: Vec3, t_max: f32) -> RegisterHit {
        // SAFETY: only called when it holds; it lets the node tests' choice be made here, once.
        unsafe { std::hint::assert_unchecked(self.isa.avx2()) };
        RegisterHit::pack(self.intersect_with(self.isa, o, d, t_max))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn occluded_avx2(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        // SAFETY: as in `intersect_avx2`.
        unsafe { std::hint::assert_unchecked(self.isa.avx2()) };
        self.occluded_with(self.isa, o, d, t_max)
    }

    #[inline(always)]
    fn intersect_with(&self, isa: Isa, o: Vec3, d: Vec3, t_max: f32) -> Option<(u32, TriangleHit)> {
        let mut best = None;
        self.tree.traverse_leaves(isa, o, d, t_max, |first, _, t_max| match self.packs[first as usize / LEAF_SLOTS].intersect(o, d, t_max) {
            Some((lane, h)) => {
                best = Some((first + lane, h));
                h.t
            }
            None => t_max,
        });
        // The triangle is looked up once, for the closest hit only.
        best.map(|(slot, h)| (self.tree.order[slot as usize], h))
    }

    #[inline(always)]
    fn occluded_with(&self, isa: Isa, o: Vec3, d: Vec3, t_max: f32) -> bool {
        self.tree.traverse_leaves_any(isa, o, d, t_max, |first, _, t_max| if self.packs[first as usize / LEAF_SLOTS].occluded(o, d, t_max) { -1.0 } else { t_max })
            < 0.0
    }
}

/// A closest hit in two integer registers, which is how the out-of-line queries return it. As
/// an `Option<(u32, TriangleHit)>` (20 bytes) it went through memory, stored field by field, and
/// the caller's 8-byte loads spanning two of those stores could not be forwarded from them (the
/// path loop's hottest instruction; renders are ~6 % faster without). A miss is the primitive
/// `u32::MAX`, which no mesh reaches (`PackedBvh::build` checks).
#[derive(Clone, Copy)]
struct RegisterHit(u64, u64);

impl RegisterHit {
    const MISS: u32 = u32::MAX;

    #[inline(always)]
    fn pack(hit: Option<(u32, TriangleHit)>) -> RegisterHit {
        let (prim, h) = hit.unwrap_or((Self::MISS, TriangleHit { t: 0.0, b1: 0.0, b2: 0.0 }));
        let pair = |a: u32, b: f32| a as u64 | (b.to_bits() as u64) << 32;
        RegisterHit(pair(prim, h.t), pair(h.b1.to_bits(), h.b2))
    }

    #[inline(always)]
    fn unpack(self) -> Option<(u32, TriangleHit)> {
        let prim = self.0 as u32;
        let high = |x: u64| f32::from_bits((x >> 32) as u32);
        (prim != Self::MISS).then(|| (prim, TriangleHit { t: high(self.0), b1: f32::from_bits(self.1 as u32), b2: high(self.1) }))
    }
}

/// The groups for the leaves of a BVH with primitive order `order` (`Bvh::order`): group k holds
/// the primitives of slots 4k .. 4k + 4, lane by lane; `vertices(prim)` gives a primitive's
/// corners.
pub fn pack_leaves(order: &[u32], vertices: impl Fn(u32) -> [Vec3; 3]) -> Vec<Tri4> {
    order
        .chunks_exact(LEAF_SLOTS)
        .map(|slots| {
            let mut g = Tri4 { p0: [Vec4::ZERO; 3], e1: [Vec4::ZERO; 3], e2: [Vec4::ZERO; 3] };
            for (lane, &prim) in slots.iter().enumerate() {
                if prim != EMPTY_SLOT {
                    let [p0, p1, p2] = vertices(prim);
                    let (e1, e2) = (p1 - p0, p2 - p0);
                    for a in 0..3 {
                        g.p0[a][lane] = p0[a];
                        g.e1[a][lane] = e1[a];
                        g.e2[a][lane] = e2[a];
                    }
                }
            }
            g
        })
        .collect()
}

/// Per lane: whether it is hit (t strictly inside (0, t_max)), t, b1, b2.
struct Lanes {
    hit: BVec4A,
    t: Vec4,
    b1: Vec4,
    b2: Vec4,
}

impl Tri4 {
    /// All four lanes of Möller–Trumbore, without back-face culling. Tests are combined as masks
    /// rather than early exits so the lanes stay in step.
    #[inline(always)]
    fn test(&self, o: Vec3, d: Vec3, t_max: f32) -> Lanes {
        let [px, py, pz] = self.p0;
        let [e1x, e1y, e1z] = self.e1;
        let [e2x, e2y, e2z] = self.e2;
        let (ox, oy, oz) = (Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z));
        let (dx, dy, dz) = (Vec4::splat(d.x), Vec4::splat(d.y), Vec4::splat(d.z));
        // pv = d × e2
        let pvx = dy * e2z - e2y * dz;
        let pvy = dz * e2x - e2z * dx;
        let pvz = dx * e2y - e2x * dy;
        let det = (e1x * pvx) + (e1y * pvy) + (e1z * pvz);
        // The scalar test's `det != 0 && det.is_finite()`. A zero or NaN det makes b1 infinite or
        // NaN, which fails the b1 test below, so only an infinite det needs its own test.
        let det_ok = det.abs().cmplt(Vec4::INFINITY);
        let inv = Vec4::ONE / det;
        let (tx, ty, tz) = (ox - px, oy - py, oz - pz);
        let b1 = ((tx * pvx) + (ty * pvy) + (tz * pvz)) * inv;
        // qv = tv × e1
        let qvx = ty * e1z - e1y * tz;
        let qvy = tz * e1x - e1z * tx;
        let qvz = tx * e1y - e1x * ty;
        let b2 = ((dx * qvx) + (dy * qvy) + (dz * qvz)) * inv;
        let t = ((e2x * qvx) + (e2y * qvy) + (e2z * qvz)) * inv;
        // As the scalar test's rejections: a NaN b1 or t fails, a NaN b2 alone does not.
        let b1_ok = Vec4::ZERO.cmple(b1) & b1.cmple(Vec4::ONE);
        let b2_ok = !(b2.cmplt(Vec4::ZERO) | Vec4::ONE.cmplt(b1 + b2));
        let t_ok = Vec4::ZERO.cmplt(t) & t.cmplt(Vec4::splat(t_max));
        Lanes { hit: det_ok & b1_ok & b2_ok & t_ok, t, b1, b2 }
    }

    /// The closest lane hit with t in (0, t_max), and its hit; among equal t the lowest lane, as
    /// testing the lanes one by one with a shrinking t_max would give.
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(u32, TriangleHit)> {
        let l = self.test(o, d, t_max);
        if !l.hit.any() {
            return None;
        }
        // The least t of the lanes hit (no NaN among them), and the first lane that has it.
        let t = Vec4::select(l.hit, l.t, Vec4::INFINITY);
        let least = Vec4::splat(t.min_element());
        let best = (t.cmpeq(least) & l.hit).bitmask().trailing_zeros() as usize & 3;
        Some((best as u32, TriangleHit { t: l.t[best], b1: l.b1[best], b2: l.b2[best] }))
    }

    /// Whether any lane is hit with t in (0, t_max).
    #[inline(always)]
    pub fn occluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        self.test(o, d, t_max).hit.any()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::intersect_triangle;
    use crate::rng::SequentialRng;

    /// A random vector in the cube [−s, s]³.
    fn v(rng: &mut SequentialRng, s: f32) -> Vec3 {
        Vec3::new(rng.next_f32() * 2.0 - 1.0, rng.next_f32() * 2.0 - 1.0, rng.next_f32() * 2.0 - 1.0) * s
    }

    /// Every lane reports bit for bit what the scalar test reports, for ordinary, degenerate and
    /// non-finite triangles and rays; the closest lane is the one a scalar loop over the leaf
    /// with a shrinking t_max picks.
    #[test]
    fn lanes_match_the_scalar_test() {
        let mut rng = SequentialRng::new(17);
        let mut hits = 0;
        let specials = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1e30, -1e30];
        for k in 0..20000 {
            let mut tris: Vec<[Vec3; 3]> = (0..1 + k % 4)
                .map(|_| {
                    let c = v(&mut rng, 2.0);
                    [c + v(&mut rng, 1.0), c + v(&mut rng, 1.0), c + v(&mut rng, 1.0)]
                })
                .collect();
            match k % 13 {
                // Degenerate: two equal corners, or all on a line.
                0 => tris[0][1] = tris[0][0],
                1 => tris[0][2] = tris[0][0] * 2.0 - tris[0][1],
                // Non-finite corners.
                2 => tris[0][1].y = specials[(k / 13) % specials.len()],
                // Duplicates: equal t in two lanes.
                3 => tris.push(tris[0]),
                _ => {}
            }
            tris.truncate(4);
            let mut o = v(&mut rng, 4.0);
            // Aim at a triangle's interior, edges or corners, or anywhere.
            let target = match k % 5 {
                0 => tris[0][0],
                1 => (tris[0][0] + tris[0][1]) * 0.5,
                2 => (tris[0][0] + tris[0][1] + tris[0][2]) / 3.0,
                _ => v(&mut rng, 3.0),
            };
            let mut d = target - o;
            match k % 17 {
                0 => d = Vec3::ZERO,
                1 => d.x = specials[(k / 17) % specials.len()],
                2 => o.z = specials[(k / 17) % specials.len()],
                3 => d = (tris[0][1] - tris[0][0]) * 0.5, // in the triangle's plane, from inside it
                _ => {}
            }
            if k % 17 == 3 {
                o = tris[0][0];
            }
            let t_max = match k % 7 {
                0 => f32::INFINITY,
                1 => f32::NAN,
                2 => 0.0,
                _ => rng.next_f32() * 2.0,
            };
            let order: Vec<u32> = (0..4).map(|i| if i < tris.len() { i as u32 } else { EMPTY_SLOT }).collect();
            let pack = pack_leaves(&order, |p| tris[p as usize])[0];

            let mut want = None;
            let mut t = t_max;
            for (i, tri) in tris.iter().enumerate() {
                if let Some(h) = intersect_triangle(*tri, o, d, t) {
                    want = Some((i as u32, h.t.to_bits(), h.b1.to_bits(), h.b2.to_bits()));
                    t = h.t;
                }
            }
            let got = pack.intersect(o, d, t_max).map(|(i, h)| (i, h.t.to_bits(), h.b1.to_bits(), h.b2.to_bits()));
            assert_eq!(got, want, "case {k}: {tris:?} o {o:?} d {d:?} t_max {t_max}");
            hits += want.is_some() as usize;
            let any = tris.iter().any(|tri| intersect_triangle(*tri, o, d, t_max).is_some());
            assert_eq!(pack.occluded(o, d, t_max), any, "case {k}");
        }
        assert!(hits > 2000, "only {hits} hits: the cases test little");
    }

    /// The structure's queries give bit for bit the same answers on every instruction set, and
    /// the closest distance a brute-force loop over the triangles finds.
    #[test]
    fn every_isa_answers_alike() {
        let mut rng = SequentialRng::new(23);
        let mut tris: Vec<[Vec3; 3]> = (0..3000)
            .map(|_| {
                let c = v(&mut rng, 10.0);
                [c + v(&mut rng, 0.7), c + v(&mut rng, 0.7), c + v(&mut rng, 0.7)]
            })
            .collect();
        // Large ones, degenerate ones and exact duplicates (equal t in different leaves).
        for i in (0..tris.len()).step_by(97) {
            tris[i] = [v(&mut rng, 10.0), v(&mut rng, 10.0), v(&mut rng, 10.0)];
        }
        for i in (5..tris.len()).step_by(89) {
            tris[i][2] = tris[i][1];
        }
        for i in (7..tris.len()).step_by(61) {
            tris[i] = tris[i - 1];
        }
        let detected = PackedBvh::build(tris.len(), |i| tris[i as usize]);
        let baseline = detected.clone().with_isa(Isa::BASELINE);
        let mut hits = 0;
        for k in 0..4000 {
            let o = v(&mut rng, 14.0);
            let mut d = v(&mut rng, 1.0);
            if k % 9 == 0 {
                d[k % 3] = 0.0;
            }
            let t_max = if k % 4 == 0 { f32::INFINITY } else { rng.next_f32() * 30.0 };
            let bits = |r: Option<(u32, TriangleHit)>| r.map(|(p, h)| (p, h.t.to_bits(), h.b1.to_bits(), h.b2.to_bits()));
            let got = bits(detected.intersect(o, d, t_max));
            assert_eq!(got, bits(baseline.intersect(o, d, t_max)), "ray {k}");
            let brute = tris.iter().filter_map(|&tri| intersect_triangle(tri, o, d, t_max)).map(|h| h.t).reduce(f32::min);
            assert_eq!(got.map(|g| f32::from_bits(g.1)), brute, "ray {k}");
            assert_eq!(detected.occluded(o, d, t_max), brute.is_some(), "ray {k}");
            assert_eq!(baseline.occluded(o, d, t_max), brute.is_some(), "ray {k}");
            hits += brute.is_some() as usize;
        }
        assert!(hits > 500, "only {hits} hits");
    }
}
