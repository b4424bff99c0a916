//! Our binned-SAH BVH (`geometry::bvh`, through `TriangleMesh`) against the `obvhs` crate.
//!
//! `cargo bench -p pathsweep-core --features bvh-bench --bench bvh` (plain `main`, no harness). Single-threaded.
//! For each mesh generated below it measures build time, closest-hit rays/s (incoherent and
//! camera-coherent) and any-hit (occlusion) rays/s, checks that every structure finds the same
//! closest-hit distances, prints a Markdown table and writes it to `benches/bvh_results.md`
//! (between its `<!-- bvh-bench:begin/end -->` markers, keeping the text around them; set
//! `BVH_BENCH_OUT=-` to skip writing, or to another path). `BVH_BENCH_QUICK=1` runs fewer rays and
//! repetitions (a smoke test, not numbers to quote); `BVH_BENCH_DEBUG=N` prints up to N disagreeing rays
//! per scene and variant.
//!
//! Every section is timed both by `Instant` (wall) and by the thread's on-CPU clock; on a shared
//! machine the latter is the one to compare, and the report gives the wall/CPU ratio.
//!
//! Variants:
//! - `ours`: `TriangleMesh::new` (binned SAH on three axes, ≤4 triangles per leaf, collapsed into an
//!   8-wide tree with ordered traversal, AVX2 node test where the machine has it; each leaf's
//!   triangles stored as one structure-of-arrays group and tested 4-wide, `geometry::tri4`),
//!   `intersect`/`occluded`.
//! - `obvhs CWBVH`: `build_cwbvh_from_tris` with the `medium_build` preset (PLOC + reinsertion,
//!   collapsed to a compressed 8-wide BVH, ≤3 prims per leaf, SSE node test), triangles re-laid
//!   out as `RtTriangle` in BVH order (the crate's CPU fast path, as in its examples).
//! - `obvhs CWBVH fast`: the same with the `fast_build` preset.
//! - `obvhs BVH2`: `build_bvh2_from_tris` with `medium_build`, `RtTriangle` in BVH order.
//! - `ours, inline verts`: our `Bvh` and traversal, testing one triangle at a time (scalar
//!   `intersect_triangle`) with its vertices stored inline (not through `indices`): the leaf test
//!   before the 4-wide groups, to separate the leaf test from tree quality and traversal.
//!
//! Build times start from the same indexed mesh (positions + indices) and include everything a
//! renderer would need before tracing: our per-triangle boxes, or obvhs's triangle conversion and
//! the reordered `RtTriangle` array. Closest-hit queries return the original triangle index and
//! barycentrics in every variant (obvhs: `primitive_indices` lookup + `compute_barycentric`).

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::{Duration, Instant};

use obvhs::bvh2::{builder::build_bvh2_from_tris, Bvh2};
use obvhs::cwbvh::{builder::build_cwbvh_from_tris, CwBvh};
use obvhs::ray::{Ray as ORay, RayHit};
use obvhs::rt_triangle::RtTriangle;
use obvhs::triangle::Triangle as OTriangle;
use obvhs::BvhBuildParams;
use pathsweep_core::geometry::bvh::Bvh;
use pathsweep_core::geometry::mesh::intersect_triangle;
use pathsweep_core::geometry::TriangleMesh;
use pathsweep_core::math::Aabb;
use pathsweep_core::math::Vec3;

// ---------------------------------------------------------------------------------------------
// Deterministic random numbers (PCG32).

struct Pcg(u64);

impl Pcg {
    fn new(seed: u64) -> Self {
        let mut p = Pcg(seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407));
        p.next_u32();
        p
    }
    fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }
    fn f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
    fn in_box(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        Vec3::new(self.range(lo.x, hi.x), self.range(lo.y, hi.y), self.range(lo.z, hi.z))
    }
    fn unit_vector(&mut self) -> Vec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

// ---------------------------------------------------------------------------------------------
// Meshes.

#[derive(Clone, Default)]
struct MeshData {
    positions: Vec<Vec3>,
    indices: Vec<[u32; 3]>,
}

impl MeshData {
    fn append(&mut self, other: &MeshData) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.indices.extend(other.indices.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }
    fn quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&[a, b, c, d]);
        self.indices.push([base, base + 1, base + 2]);
        self.indices.push([base, base + 2, base + 3]);
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for p in &self.positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        (lo, hi)
    }
}

/// UV sphere with `stacks` latitude bands and `slices` longitude segments (poles as fans).
fn uv_sphere(center: Vec3, radius: f32, stacks: u32, slices: u32) -> MeshData {
    let mut m = MeshData::default();
    m.positions.push(center + Vec3::new(0.0, radius, 0.0));
    for i in 1..stacks {
        let theta = std::f32::consts::PI * i as f32 / stacks as f32;
        for j in 0..slices {
            let phi = std::f32::consts::TAU * j as f32 / slices as f32;
            let dir = Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            m.positions.push(center + radius * dir);
        }
    }
    m.positions.push(center - Vec3::new(0.0, radius, 0.0));
    let ring = |i: u32, j: u32| 1 + (i - 1) * slices + (j % slices);
    let south = m.positions.len() as u32 - 1;
    for j in 0..slices {
        m.indices.push([0, ring(1, j + 1), ring(1, j)]);
        m.indices.push([south, ring(stacks - 1, j), ring(stacks - 1, j + 1)]);
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            let (a, b, c, d) = (ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j));
            m.indices.push([a, b, c]);
            m.indices.push([a, c, d]);
        }
    }
    m
}

fn hash2(x: i32, y: i32, seed: u32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h & 0xff_ffff) as f32 / 0xff_ffff as f32 * 2.0 - 1.0
}

fn value_noise(x: f32, y: f32, seed: u32) -> f32 {
    let (xi, yi) = (x.floor() as i32, y.floor() as i32);
    let (fx, fy) = (x - xi as f32, y - yi as f32);
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    let a = hash2(xi, yi, seed) + (hash2(xi + 1, yi, seed) - hash2(xi, yi, seed)) * sx;
    let b = hash2(xi, yi + 1, seed) + (hash2(xi + 1, yi + 1, seed) - hash2(xi, yi + 1, seed)) * sx;
    a + (b - a) * sy
}

/// A height field on an `n`×`n` quad grid over [-5, 5]² with fractal value noise (2n² triangles).
fn terrain(n: u32) -> MeshData {
    let mut m = MeshData::default();
    let size = 10.0;
    for i in 0..=n {
        for j in 0..=n {
            let u = i as f32 / n as f32;
            let v = j as f32 / n as f32;
            let (x, z) = ((u - 0.5) * size, (v - 0.5) * size);
            let mut h = 0.0;
            let mut amp = 1.2;
            let mut freq = 0.35;
            for octave in 0..6 {
                h += amp * value_noise(x * freq, z * freq, octave);
                amp *= 0.5;
                freq *= 2.0;
            }
            m.positions.push(Vec3::new(x, h, z));
        }
    }
    let idx = |i: u32, j: u32| i * (n + 1) + j;
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            m.indices.push([a, b, c]);
            m.indices.push([a, c, d]);
        }
    }
    m
}

/// `count` independent triangles with centres uniform in a 10³ cube and edges up to ~0.35.
fn soup(count: usize, seed: u64) -> MeshData {
    let mut rng = Pcg::new(seed);
    let mut m = MeshData::default();
    for _ in 0..count {
        let c = rng.in_box(Vec3::splat(-5.0), Vec3::splat(5.0));
        let base = m.positions.len() as u32;
        for _ in 0..3 {
            let off = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * 0.2;
            m.positions.push(c + off);
        }
        m.indices.push([base, base + 1, base + 2]);
    }
    m
}

/// Axis-aligned box rotated about y, as 12 triangles.
fn rotated_box(center: Vec3, half: Vec3, angle: f32) -> MeshData {
    let (s, c) = angle.sin_cos();
    let p = |x: f32, y: f32, z: f32| {
        let v = Vec3::new(x * half.x, y * half.y, z * half.z);
        center + Vec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
    };
    let mut m = MeshData::default();
    m.quad(p(-1., -1., -1.), p(1., -1., -1.), p(1., -1., 1.), p(-1., -1., 1.));
    m.quad(p(-1., 1., -1.), p(-1., 1., 1.), p(1., 1., 1.), p(1., 1., -1.));
    m.quad(p(-1., -1., -1.), p(-1., 1., -1.), p(1., 1., -1.), p(1., -1., -1.));
    m.quad(p(-1., -1., 1.), p(1., -1., 1.), p(1., 1., 1.), p(-1., 1., 1.));
    m.quad(p(-1., -1., -1.), p(-1., -1., 1.), p(-1., 1., 1.), p(-1., 1., -1.));
    m.quad(p(1., -1., -1.), p(1., 1., -1.), p(1., 1., 1.), p(1., -1., 1.));
    m
}

/// Cornell-box-like room: 5 walls (10 triangles), a ceiling light quad (2), two boxes (24) and a
/// ~2k-triangle sphere. The room spans [-1, 1] × [0, 2] × [-1, 1], open towards +z.
fn cornell() -> MeshData {
    let mut m = MeshData::default();
    let v = Vec3::new;
    m.quad(v(-1., 0., -1.), v(-1., 0., 1.), v(1., 0., 1.), v(1., 0., -1.)); // floor
    m.quad(v(-1., 2., -1.), v(1., 2., -1.), v(1., 2., 1.), v(-1., 2., 1.)); // ceiling
    m.quad(v(-1., 0., -1.), v(1., 0., -1.), v(1., 2., -1.), v(-1., 2., -1.)); // back
    m.quad(v(-1., 0., -1.), v(-1., 2., -1.), v(-1., 2., 1.), v(-1., 0., 1.)); // left
    m.quad(v(1., 0., -1.), v(1., 0., 1.), v(1., 2., 1.), v(1., 2., -1.)); // right
    m.quad(v(-0.25, 1.99, -0.25), v(0.25, 1.99, -0.25), v(0.25, 1.99, 0.25), v(-0.25, 1.99, 0.25)); // light
    m.append(&rotated_box(v(0.35, 0.3, 0.3), v(0.3, 0.3, 0.3), -0.3));
    m.append(&rotated_box(v(-0.35, 0.6, -0.3), v(0.3, 0.6, 0.3), 0.3));
    m.append(&uv_sphere(v(0.0, 1.3, 0.2), 0.3, 32, 33));
    m
}

// ---------------------------------------------------------------------------------------------
// Rays.

#[derive(Clone, Copy)]
struct QRay {
    o: Vec3,
    d: Vec3,
    t_max: f32,
}

fn incoherent_rays(n: usize, lo: Vec3, hi: Vec3, seed: u64) -> Vec<QRay> {
    let mut rng = Pcg::new(seed);
    (0..n).map(|_| QRay { o: rng.in_box(lo, hi), d: rng.unit_vector(), t_max: f32::INFINITY }).collect()
}

/// Pinhole camera, `w`×`w` pixels, one ray through each pixel centre.
fn camera_rays(w: usize, eye: Vec3, target: Vec3, fov_deg: f32) -> Vec<QRay> {
    let fwd = (target - eye).normalize();
    let right = fwd.cross(Vec3::Y).normalize();
    let up = right.cross(fwd);
    let h = (fov_deg.to_radians() * 0.5).tan();
    let mut rays = Vec::with_capacity(w * w);
    for y in 0..w {
        for x in 0..w {
            let sx = ((x as f32 + 0.5) / w as f32 * 2.0 - 1.0) * h;
            let sy = (1.0 - (y as f32 + 0.5) / w as f32 * 2.0) * h;
            rays.push(QRay { o: eye, d: (fwd + sx * right + sy * up).normalize(), t_max: f32::INFINITY });
        }
    }
    rays
}

/// Shadow-ray-like segments between two random points in the box.
fn segment_rays(n: usize, lo: Vec3, hi: Vec3, seed: u64) -> Vec<QRay> {
    let mut rng = Pcg::new(seed);
    (0..n)
        .map(|_| {
            let a = rng.in_box(lo, hi);
            let b = rng.in_box(lo, hi);
            let len = (b - a).length().max(1e-6);
            QRay { o: a, d: (b - a) / len, t_max: len * (1.0 - 1e-4) }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The structures under test.

fn to_otri(m: &MeshData) -> Vec<OTriangle> {
    m.indices
        .iter()
        .map(|&[a, b, c]| {
            let p = |i: u32| m.positions[i as usize].to_array().into();
            OTriangle { v0: p(a), v1: p(b), v2: p(c) }
        })
        .collect()
}

fn reorder(tris: &[OTriangle], order: &[u32]) -> Vec<RtTriangle> {
    order.iter().map(|&i| RtTriangle::from(&tris[i as usize])).collect()
}

enum Structure {
    Ours(TriangleMesh),
    /// Our tree and traversal, but with the three vertices of each triangle stored inline (no
    /// `indices` → `positions` indirection): how much of any gap is data layout.
    OursInline {
        bvh: Bvh,
        tris: Vec<[Vec3; 3]>,
    },
    Cw {
        bvh: CwBvh,
        tris: Vec<RtTriangle>,
    },
    Bvh2 {
        bvh: Bvh2,
        tris: Vec<RtTriangle>,
    },
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Ours,
    OursInline,
    CwMedium,
    CwFast,
    Bvh2Medium,
}

const KINDS: [Kind; 5] = [Kind::Ours, Kind::CwMedium, Kind::CwFast, Kind::Bvh2Medium, Kind::OursInline];

impl Kind {
    fn label(self) -> &'static str {
        match self {
            Kind::Ours => "ours (SAH, 8-wide)",
            Kind::OursInline => "ours, inline verts",
            Kind::CwMedium => "obvhs CWBVH",
            Kind::CwFast => "obvhs CWBVH fast",
            Kind::Bvh2Medium => "obvhs BVH2",
        }
    }
}

fn build(kind: Kind, m: &MeshData) -> Structure {
    match kind {
        Kind::Ours => Structure::Ours(TriangleMesh::new("bench", m.positions.clone(), m.indices.clone())),
        Kind::OursInline => {
            let tris: Vec<[Vec3; 3]> = m
                .indices
                .iter()
                .map(|&[a, b, c]| [m.positions[a as usize], m.positions[b as usize], m.positions[c as usize]])
                .collect();
            let boxes: Vec<Aabb> = tris.iter().map(|&t| Aabb::from_triangle(t)).collect();
            Structure::OursInline { bvh: Bvh::build(&boxes), tris }
        }
        Kind::CwMedium | Kind::CwFast => {
            let tris = to_otri(m);
            let params = if kind == Kind::CwMedium { BvhBuildParams::medium_build() } else { BvhBuildParams::fast_build() };
            let bvh = build_cwbvh_from_tris(&tris, params, &mut Duration::default());
            let tris = reorder(&tris, &bvh.primitive_indices);
            Structure::Cw { bvh, tris }
        }
        Kind::Bvh2Medium => {
            let tris = to_otri(m);
            let bvh = build_bvh2_from_tris(&tris, BvhBuildParams::medium_build(), &mut Duration::default());
            let tris = reorder(&tris, &bvh.primitive_indices);
            Structure::Bvh2 { bvh, tris }
        }
    }
}

/// Time to build: the mesh's copy into the renderer's own vectors is made outside the clock.
fn timed_build(kind: Kind, m: &MeshData) -> (Elapsed, Structure) {
    match kind {
        Kind::Ours => {
            let (p, i) = (m.positions.clone(), m.indices.clone());
            let (e, s) = time(|| TriangleMesh::new("bench", p, i));
            (e, Structure::Ours(s))
        }
        _ => time(|| build(kind, m)),
    }
}

/// (original triangle, t, b1, b2) of the closest hit.
type HitOut = Option<(u32, f32, f32, f32)>;

#[inline(always)]
fn oray(r: &QRay) -> ORay {
    ORay::new(r.o.to_array().into(), r.d.to_array().into(), 0.0, r.t_max)
}

impl Structure {
    #[inline(always)]
    fn closest(&self, r: &QRay) -> HitOut {
        match self {
            Structure::Ours(mesh) => mesh.intersect(r.o, r.d, r.t_max).map(|(p, h)| (p, h.t, h.b1, h.b2)),
            Structure::OursInline { bvh, tris } => {
                let mut best = None;
                bvh.traverse(r.o, r.d, r.t_max, |prim, tmax| match intersect_triangle(tris[prim as usize], r.o, r.d, tmax) {
                    Some(h) => {
                        best = Some((prim, h.t, h.b1, h.b2));
                        h.t
                    }
                    None => tmax,
                });
                best
            }
            Structure::Cw { bvh, tris } => {
                let ray = oray(r);
                let mut hit = RayHit::none();
                if bvh.ray_traverse(ray, &mut hit, |ray, id| tris[id].intersect(ray)) {
                    let id = hit.primitive_id as usize;
                    let bc = tris[id].compute_barycentric(&ray);
                    Some((bvh.primitive_indices[id], hit.t, bc.x, bc.y))
                } else {
                    None
                }
            }
            Structure::Bvh2 { bvh, tris } => {
                let ray = oray(r);
                let mut hit = RayHit::none();
                if bvh.ray_traverse(ray, &mut hit, |ray, id| tris[id].intersect(ray)) {
                    let id = hit.primitive_id as usize;
                    let bc = tris[id].compute_barycentric(&ray);
                    Some((bvh.primitive_indices[id], hit.t, bc.x, bc.y))
                } else {
                    None
                }
            }
        }
    }

    #[inline(always)]
    fn occluded(&self, r: &QRay) -> bool {
        match self {
            Structure::Ours(mesh) => mesh.occluded(r.o, r.d, r.t_max),
            Structure::OursInline { bvh, tris } => {
                bvh.traverse(r.o, r.d, r.t_max, |prim, tmax| {
                    if intersect_triangle(tris[prim as usize], r.o, r.d, tmax).is_some() {
                        -1.0
                    } else {
                        tmax
                    }
                }) < 0.0
            }
            Structure::Cw { bvh, tris } => !bvh.ray_traverse_miss(oray(r), |ray, id| tris[id].intersect(ray)),
            Structure::Bvh2 { bvh, tris } => !bvh.ray_traverse_miss(oray(r), |ray, id| tris[id].intersect(ray)),
        }
    }

    /// Bytes of acceleration data beyond the indexed mesh itself.
    fn accel_bytes(&self) -> usize {
        match self {
            Structure::Ours(m) => {
                m.bvh.tree.nodes.len() * std::mem::size_of_val(&m.bvh.tree.nodes[0])
                    + m.bvh.tree.order.len() * 4
                    + m.bvh.packs.len() * std::mem::size_of_val(&m.bvh.packs[0])
            }
            Structure::OursInline { bvh, tris } => {
                bvh.nodes.len() * std::mem::size_of_val(&bvh.nodes[0]) + bvh.order.len() * 4 + tris.len() * 36
            }
            Structure::Cw { bvh, tris } => {
                bvh.nodes.len() * std::mem::size_of_val(&bvh.nodes[0])
                    + bvh.primitive_indices.len() * 4
                    + tris.len() * std::mem::size_of::<RtTriangle>()
            }
            Structure::Bvh2 { bvh, tris } => {
                bvh.nodes.len() * std::mem::size_of_val(&bvh.nodes[0])
                    + bvh.primitive_indices.len() * 4
                    + tris.len() * std::mem::size_of::<RtTriangle>()
            }
        }
    }
}

/// On-CPU time of the calling thread in seconds (`CLOCK_THREAD_CPUTIME_ID`): unlike wall time it
/// does not count the time the thread waits for a core, which matters on a shared 2-core box.
#[cfg(target_os = "linux")]
fn thread_cpu_s() -> f64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: plain libc call writing into a local of the layout it expects (64-bit Linux).
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu_s() -> f64 {
    f64::NAN
}

/// Wall (`Instant`) and on-CPU seconds of one timed section.
#[derive(Clone, Copy)]
struct Elapsed {
    wall: f64,
    cpu: f64,
}

fn time<R>(f: impl FnOnce() -> R) -> (Elapsed, R) {
    let c0 = thread_cpu_s();
    let t0 = Instant::now();
    let r = f();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = thread_cpu_s() - c0;
    (Elapsed { wall, cpu }, r)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

// ---------------------------------------------------------------------------------------------
// Agreement.

#[derive(Default)]
struct Agreement {
    rays: usize,
    hit_miss: usize,
    t_differs: usize,
    prim_differs: usize,
    max_rel: f32,
    /// Largest |Δb1|, |Δb2| where both found the same triangle.
    max_bary: f32,
    occl_rays: usize,
    occl_differs: usize,
}

fn compare(reference: &[HitOut], other: &[HitOut], ag: &mut Agreement) {
    for (a, b) in reference.iter().zip(other) {
        ag.rays += 1;
        match (a, b) {
            (None, None) => {}
            (Some(_), None) | (None, Some(_)) => ag.hit_miss += 1,
            (Some((pa, ta, a1, a2)), Some((pb, tb, b1, b2))) => {
                let rel = (ta - tb).abs() / ta.abs().max(1.0);
                if rel > 1e-4 {
                    ag.t_differs += 1;
                    continue;
                }
                ag.max_rel = ag.max_rel.max(rel);
                if pa != pb {
                    ag.prim_differs += 1;
                } else {
                    ag.max_bary = ag.max_bary.max((a1 - b1).abs()).max((a2 - b2).abs());
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------

struct Case {
    name: &'static str,
    mesh: MeshData,
    eye: Vec3,
    target: Vec3,
    fov: f32,
}

/// Medians of one variant on one scene: [build s, incoherent, coherent, occlusion rays/s], by clock.
#[derive(Default, Clone)]
struct Row {
    wall: [f64; 4],
    cpu: [f64; 4],
    bytes: usize,
}

struct CaseResult {
    name: String,
    tris: usize,
    rows: Vec<Row>,
    agreements: Vec<Agreement>,
    hit_frac: [f64; 3],
}

fn table(md: &mut String, results: &[CaseResult], cpu_clock: bool) {
    let _ = writeln!(
        md,
        "| scene (triangles) | metric | {} | CWBVH vs ours |",
        KINDS.iter().map(|k| k.label()).collect::<Vec<_>>().join(" | ")
    );
    let _ = writeln!(md, "|---|---|{}---:|", "---:|".repeat(KINDS.len()));
    let names = ["build (ms)", "closest hit, incoherent (Mray/s)", "closest hit, coherent (Mray/s)", "occlusion (Mray/s)"];
    for c in results {
        for (mi, metric) in names.iter().enumerate() {
            let vals: Vec<f64> = c
                .rows
                .iter()
                .map(|r| {
                    let v = if cpu_clock { r.cpu[mi] } else { r.wall[mi] };
                    if mi == 0 {
                        v * 1e3
                    } else {
                        v / 1e6
                    }
                })
                .collect();
            // Speed-up of obvhs CWBVH (medium) over ours: >1 means obvhs is faster.
            let speedup = if mi == 0 { vals[0] / vals[1] } else { vals[1] / vals[0] };
            let hit = if mi == 0 { String::new() } else { format!(" [{:.0}% hit]", 100.0 * c.hit_frac[mi - 1]) };
            let scene = if mi == 0 { format!("{} ({})", c.name, c.tris) } else { String::new() };
            let verdict = if speedup >= 1.0 {
                format!("obvhs {speedup:.2}× faster")
            } else {
                format!("ours {:.2}× faster", 1.0 / speedup)
            };
            let cells: Vec<String> = vals.iter().map(|v| format!("{v:.2}")).collect();
            let _ = writeln!(md, "| {scene} | {metric}{hit} | {} | {verdict} |", cells.join(" | "));
        }
        let kib: Vec<String> = c.rows.iter().map(|r| format!("{:.0}", r.bytes as f64 / 1024.0)).collect();
        let _ = writeln!(md, "|  | accel. memory (KiB) | {} | |", kib.join(" | "));
    }
}

fn main() {
    let quick = std::env::var_os("BVH_BENCH_QUICK").is_some_and(|v| v != "0");
    // BVH_BENCH_DEBUG=N: print up to N disagreeing closest-hit rays per scene and variant.
    let debug_limit: usize = std::env::var("BVH_BENCH_DEBUG").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let debug = debug_limit > 0;
    let (n_rays, cam_w, reps, build_reps) = if quick { (20_000, 128, 3, 3) } else { (100_000, 256, 7, 7) };

    let cases = [
        Case {
            name: "UV sphere",
            mesh: uv_sphere(Vec3::ZERO, 1.0, 32, 33),
            eye: Vec3::new(0.3, 0.8, 3.5),
            target: Vec3::ZERO,
            fov: 45.0,
        },
        Case {
            name: "noisy terrain",
            mesh: terrain(224),
            eye: Vec3::new(0.0, 4.0, 8.0),
            target: Vec3::new(0.0, 0.0, -1.0),
            fov: 60.0,
        },
        Case { name: "triangle soup", mesh: soup(50_000, 7), eye: Vec3::new(3.0, 4.0, 14.0), target: Vec3::ZERO, fov: 50.0 },
        Case {
            name: "Cornell box + sphere",
            mesh: cornell(),
            eye: Vec3::new(0.0, 1.0, 3.4),
            target: Vec3::new(0.0, 1.0, 0.0),
            fov: 40.0,
        },
    ];

    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().next().unwrap_or("?").to_string())
        .unwrap_or_else(|_| "?".into());
    println!("machine: {cpu}, {cores} cores; load average at start {load}; single-threaded measurements");
    println!(
        "{n_rays} rays per incoherent/occlusion set, {cam_w}x{cam_w} camera rays, median of {reps} runs ({build_reps} builds){}",
        if quick { " [QUICK]" } else { "" }
    );

    let mut results: Vec<CaseResult> = Vec::new();
    let (mut total_wall, mut total_cpu) = (0.0f64, 0.0f64);
    for (ci, case) in cases.iter().enumerate() {
        let m = &case.mesh;
        let (lo, hi) = m.bounds();
        let incoherent = incoherent_rays(n_rays, lo, hi, 100 + ci as u64);
        let coherent = camera_rays(cam_w, case.eye, case.target, case.fov);
        let segments = segment_rays(n_rays, lo, hi, 200 + ci as u64);

        // samples[k][metric] = (wall, cpu) per repetition; metric 0 = build seconds, else rays/s.
        let mut samples: Vec<[Vec<Elapsed>; 4]> = (0..KINDS.len()).map(|_| Default::default()).collect();
        // Builds, interleaved across variants so that background load hits them alike.
        for _ in 0..build_reps {
            for (k, &kind) in KINDS.iter().enumerate() {
                let (e, s) = timed_build(kind, m);
                black_box(&s);
                samples[k][0].push(e);
            }
        }
        let structures: Vec<Structure> = KINDS.iter().map(|&k| build(k, m)).collect();

        let mut out_inc: Vec<Vec<HitOut>> = vec![Vec::new(); KINDS.len()];
        let mut out_coh: Vec<Vec<HitOut>> = vec![Vec::new(); KINDS.len()];
        let mut out_occ: Vec<Vec<bool>> = vec![Vec::new(); KINDS.len()];
        for _ in 0..reps {
            for (k, s) in structures.iter().enumerate() {
                let closest = |rays: &[QRay]| {
                    time(|| {
                        let mut out = Vec::with_capacity(rays.len());
                        for r in rays {
                            out.push(s.closest(black_box(r)));
                        }
                        out
                    })
                };
                let (e, out) = closest(&incoherent);
                samples[k][1].push(e);
                out_inc[k] = black_box(out);
                let (e, out) = closest(&coherent);
                samples[k][2].push(e);
                out_coh[k] = black_box(out);
                let (e, out) = time(|| {
                    let mut out = Vec::with_capacity(segments.len());
                    for r in &segments {
                        out.push(s.occluded(black_box(r)));
                    }
                    out
                });
                samples[k][3].push(e);
                out_occ[k] = black_box(out);
            }
        }

        let counts = [1.0, incoherent.len() as f64, coherent.len() as f64, segments.len() as f64];
        let hit_frac = [
            out_inc[0].iter().filter(|h| h.is_some()).count() as f64 / incoherent.len() as f64,
            out_coh[0].iter().filter(|h| h.is_some()).count() as f64 / coherent.len() as f64,
            out_occ[0].iter().filter(|&&b| b).count() as f64 / segments.len() as f64,
        ];
        let mut rows = Vec::new();
        let mut agreements = Vec::new();
        for (k, s) in structures.iter().enumerate() {
            let mut row = Row { bytes: s.accel_bytes(), ..Default::default() };
            for mi in 0..4 {
                for e in &samples[k][mi] {
                    total_wall += e.wall;
                    total_cpu += e.cpu;
                }
                let conv = |t: f64| if mi == 0 { t } else { counts[mi] / t };
                row.wall[mi] = median(samples[k][mi].iter().map(|e| conv(e.wall)).collect());
                row.cpu[mi] = median(samples[k][mi].iter().map(|e| conv(e.cpu)).collect());
            }
            rows.push(row);
            let mut ag = Agreement::default();
            if k > 0 {
                compare(&out_inc[0], &out_inc[k], &mut ag);
                compare(&out_coh[0], &out_coh[k], &mut ag);
                ag.occl_rays = segments.len();
                ag.occl_differs = out_occ[0].iter().zip(&out_occ[k]).filter(|(a, b)| a != b).count();
                if debug {
                    let all: Vec<&QRay> = incoherent.iter().chain(coherent.iter()).collect();
                    let ours: Vec<&HitOut> = out_inc[0].iter().chain(out_coh[0].iter()).collect();
                    let theirs: Vec<&HitOut> = out_inc[k].iter().chain(out_coh[k].iter()).collect();
                    let mut shown = 0;
                    for i in 0..all.len() {
                        let differs = match (ours[i], theirs[i]) {
                            (None, None) => false,
                            (Some((_, a, ..)), Some((_, b, ..))) => (a - b).abs() / a.abs().max(1.0) > 1e-4,
                            _ => true,
                        };
                        if differs && shown < debug_limit {
                            shown += 1;
                            let r = all[i];
                            println!(
                                "  [{}] {} ray {i}: o={:?} d={:?} ours={:?} obvhs={:?}",
                                case.name,
                                KINDS[k].label(),
                                r.o,
                                r.d,
                                ours[i],
                                theirs[i]
                            );
                        }
                    }
                }
            }
            agreements.push(ag);
        }
        println!("  done: {} ({} triangles)", case.name, m.indices.len());
        results.push(CaseResult { name: case.name.to_string(), tris: m.indices.len(), rows, agreements, hit_frac });
    }
    let load_end = std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().next().unwrap_or("?").to_string())
        .unwrap_or_else(|_| "?".into());
    let contention = total_wall / total_cpu;

    // ----- report -----
    let mut md = String::new();
    let _ = writeln!(md, "## Run: {cpu}, {cores} cores{}\n", if quick { " (QUICK smoke run, not for quoting)" } else { "" });
    let _ = writeln!(
        md,
        "Single-threaded; obvhs without its `parallel` feature. {n_rays} closest-hit rays per incoherent set (random \
         origin in the mesh bounds, uniform direction), {cam_w}×{cam_w} pinhole-camera primary rays, {n_rays} occlusion \
         segments (between two random points in the bounds). Median of {reps} runs ({build_reps} builds), variants \
         interleaved. Load average {load} at start, {load_end} at end; summed wall time / summed on-CPU time of all \
         timed sections = {contention:.2} (1.00 = never waited for a core).\n"
    );
    let _ = writeln!(md, "### Wall clock (`std::time::Instant`)\n");
    table(&mut md, &results, false);
    let _ = writeln!(md, "\n### On-CPU time of the benchmark thread (`CLOCK_THREAD_CPUTIME_ID`, excludes waiting for a core)\n");
    table(&mut md, &results, true);
    let _ = writeln!(
        md,
        "\nLast column: obvhs CWBVH (`medium_build`) against ours — its throughput over ours, or our build time over its. \
         Memory: our nodes + index permutation (+ the 4-wide leaf groups for `ours`, inline triangles for \
         `inline verts`); obvhs nodes + index permutation + its re-laid-out `RtTriangle`s \
         (64 B each); neither counts the indexed mesh itself.\n"
    );
    let _ = writeln!(md, "### Agreement with our closest hits\n");
    let _ = writeln!(
        md,
        "Every closest-hit ray above (incoherent + coherent) and every occlusion segment, compared with our BVH's \
         answer; `t` agrees when the relative difference is ≤ 1e-4. Barycentrics: ours `(b1, b2)` are the weights \
         of vertices 1 and 2; obvhs's `compute_barycentric` returns the same pair.\n"
    );
    let _ = writeln!(md, "| scene | variant | rays | hit/miss disagree | t differs | same t, other triangle | max rel. Δt (agreeing) | max Δ(b1, b2) (same triangle) | occlusion disagree |");
    let _ = writeln!(md, "|---|---|---:|---:|---:|---:|---:|---:|---:|");
    for c in &results {
        for (k, ag) in c.agreements.iter().enumerate().skip(1) {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {:.1e} | {:.1e} | {} / {} |",
                c.name,
                KINDS[k].label(),
                ag.rays,
                ag.hit_miss,
                ag.t_differs,
                ag.prim_differs,
                ag.max_rel,
                ag.max_bary,
                ag.occl_differs,
                ag.occl_rays
            );
        }
    }
    println!("\n{md}");

    // The generated part goes between the markers of an existing results file, so that the
    // hand-written conclusion around it survives a rerun; otherwise it becomes the whole file.
    let out = std::env::var("BVH_BENCH_OUT")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../../benches/bvh_results.md").to_string());
    if out != "-" {
        const BEGIN: &str = "<!-- bvh-bench:begin -->";
        const END: &str = "<!-- bvh-bench:end -->";
        let generated = format!("{BEGIN}\n{md}{END}\n");
        let text = match std::fs::read_to_string(&out) {
            Ok(old) => match (old.find(BEGIN), old.find(END)) {
                (Some(a), Some(b)) if a < b => {
                    format!("{}{generated}\n{}", &old[..a], old[b + END.len()..].trim_start_matches('\n'))
                }
                _ => format!("# BVH benchmark: our BVH vs obvhs\n\n{generated}"),
            },
            Err(_) => format!("# BVH benchmark: our BVH vs obvhs\n\n{generated}"),
        };
        match std::fs::write(&out, &text) {
            Ok(()) => println!("written to {out}"),
            Err(e) => eprintln!("could not write {out}: {e}"),
        }
    }
}
