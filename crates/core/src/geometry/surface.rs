//! Posing a surface address (instance, primitive, barycentrics) at a time.
//!
//! World positions are always derived here, never stored as the truth: the time perturbation
//! re-poses the same address at another moment. Only instances that never move keep world-space
//! copies of their triangles to pose on (`world_mesh::WorldMesh`).

use std::ops::{Add, Mul};

use super::accel::{Accel, Hit};
use super::deform::Corners;
use super::mesh::TriangleMesh;
use super::placement::{self, Placement};
use super::offset::Offset;
use super::ray::Ray;
use crate::math::{gamma, Frame, Vec2, Vec3, Vec3A, Vec4};

#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    pub p: Vec3,
    /// Absolute error bound on each coordinate of `p`, widened by the ray-triangle test's own
    /// uncertainty near the surface: what a ray leaving `p` must clear.
    pub p_error: Vec3,
    /// Geometric normal of the front face in world space: the face whose corners wind
    /// counter-clockwise seen from the front in object space, which stays the front under a
    /// mirroring transform (glTF: its winding turns clockwise).
    pub ng: Vec3,
    /// Shading frame; `frame.n` is the interpolated normal, turned to the side of `ng` (and
    /// bent by the material's normal map where `Scene::pose` poses it). With mesh tangents
    /// `frame.s` follows the tangent and `frame.t` is glTF's bitangent, which may make the
    /// frame left-handed.
    pub frame: Frame,
    pub uv: Vec2,
    pub instance: u32,
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
    pub time: f64,
    pub material: u32,
    /// World area of the triangle at this time (for area-measure pdfs).
    pub triangle_area: f32,
}

/// A posed point without its shading frame: what is read of points sampled on emitters, whose
/// emission and densities are defined by `ng` (the shadow ray needs `p` and its error, records
/// the address). The fields mean what `SurfacePoint`'s do.
#[derive(Clone, Copy, Debug)]
pub struct GeometricPoint {
    pub p: Vec3,
    pub p_error: Vec3,
    pub ng: Vec3,
    pub uv: Vec2,
    pub instance: u32,
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
    pub material: u32,
    pub triangle_area: f32,
}

impl GeometricPoint {
    #[inline]
    pub fn offset(&self) -> Offset {
        Offset::new(self.p, self.p_error, self.ng)
    }
}

/// What posing produces: a full surface point, or a geometric one that skips the shading
/// normal and frame.
trait Posed {
    const SHADING: bool;
    /// `ns` is the unit shading normal, `tangent` the world tangent and its handedness where
    /// the mesh has them (neither is computed without `SHADING`).
    fn assemble(g: GeometricPoint, time: f64, ns: Vec3A, tangent: Option<(Vec3, f32)>) -> Self;
}

impl Posed for GeometricPoint {
    const SHADING: bool = false;
    #[inline(always)]
    fn assemble(g: GeometricPoint, _: f64, _: Vec3A, _: Option<(Vec3, f32)>) -> Self {
        g
    }
}

impl Posed for SurfacePoint {
    const SHADING: bool = true;
    #[inline(always)]
    fn assemble(g: GeometricPoint, time: f64, ns: Vec3A, tangent: Option<(Vec3, f32)>) -> Self {
        let GeometricPoint { p, p_error, ng, uv, instance, prim, b1, b2, material, triangle_area } = g;
        let ns = Vec3::from(ns);
        let frame = match tangent {
            Some((t, handedness)) => Frame::from_normal_tangent(ns, t, handedness),
            None => Frame::from_normal(ns),
        };
        SurfacePoint { p, p_error, ng, frame, uv, instance, prim, b1, b2, time, material, triangle_area }
    }
}

impl Accel {
    /// World-space geometry of a surface address at time t.
    pub fn pose(&self, instance: u32, prim: u32, b1: f32, b2: f32, time: f64) -> SurfacePoint {
        self.pose_with(instance, prim, b1, b2, time)
    }

    /// `pose` without the shading normal and frame, for points sampled on emitters: it saves the
    /// normal interpolation, the frame and their copies at every light sample.
    pub fn pose_geometric(&self, instance: u32, prim: u32, b1: f32, b2: f32, time: f64) -> GeometricPoint {
        self.pose_with(instance, prim, b1, b2, time)
    }

    #[inline(always)]
    fn pose_with<T: Posed>(&self, instance: u32, prim: u32, b1: f32, b2: f32, time: f64) -> T {
        let i = instance as usize;
        let inst = &self.instances[i];
        let mesh = &self.meshes[inst.mesh];
        let at = Address { instance, prim, b1, b2, time, material: inst.material as u32 };
        // Flattened instances never move and are hit on their world triangles, so they are posed
        // on those; instanced ones go through their mesh, at the address's time if they move.
        let world = self.world_mesh(i);
        match (self.fixed(i), world.triangles.get(prim as usize)) {
            (Some(pl), Some(tri)) => {
                let (p, p_error) = tri.point(b1, b2);
                let ns = world.normals.as_deref().filter(|_| T::SHADING).map(|n| interpolate(n, mesh.indices[prim as usize], b1, b2));
                shade::<T>(mesh, pl, p, p_error, tri.face, ns, mesh_tangent::<T>(mesh, at), at)
            }
            (Some(pl), None) => pose_on_mesh::<T>(mesh, pl, at),
            (None, _) => self.pose_moving::<T>(mesh, at),
        }
    }

    /// Out of line: inlined, the placement cache's code made every pose save and restore
    /// registers that only this route needs.
    #[inline(never)]
    fn pose_moving<T: Posed>(&self, mesh: &TriangleMesh, at: Address) -> T {
        let i = at.instance as usize;
        let inst = &self.instances[i];
        placement::with_cached(self.id(), i, at.time, || inst.motion.at(at.time), |pl| match &inst.deformation {
            None => pose_on_mesh::<T>(mesh, pl, at),
            Some(deformation) => pose_deformed::<T>(mesh, pl, deformation.corners(mesh, at.prim, at.time), at),
        })
    }

    pub fn pose_hit(&self, hit: &Hit, time: f64) -> SurfacePoint {
        self.pose(hit.instance, hit.prim, hit.b1, hit.b2, time)
    }
}

/// A triangle's world front-face normal (xyz) and doubled area (w) as placed by `pl`.
#[inline]
pub(crate) fn world_face(pl: &Placement, [p0, p1, p2]: [Vec3A; 3]) -> Vec4 {
    let o2w = &pl.object_to_world;
    let c = o2w.transform_vector3a(p1 - p0).cross(o2w.transform_vector3a(p2 - p0));
    let area2 = c.length();
    // A mirroring turns the transformed edges' winding, and with it their cross product, to the
    // inside; glTF keeps the front where the normal matrix carries the object-space front, so
    // a mirrored closed mesh still shows its front faces outside.
    let c = if pl.mirrors { -c } else { c };
    let ng = if area2 > 0.0 { c / area2 } else { Vec3A::Z };
    ng.extend(area2)
}

/// The address being posed, with the instance's material.
#[derive(Clone, Copy)]
struct Address {
    instance: u32,
    prim: u32,
    b1: f32,
    b2: f32,
    time: f64,
    material: u32,
}

/// Posing through the object-space mesh and the placement at the address's time: the route of
/// instances that move (or are instanced rather than flattened). In SIMD lanes (`Vec3A`).
#[inline]
fn pose_on_mesh<T: Posed>(mesh: &TriangleMesh, pl: &Placement, at: Address) -> T {
    let corners = mesh.vertices(at.prim as usize).map(Vec3A::from);
    let ns = mesh.normals.as_deref().filter(|_| T::SHADING).map(|n| interpolate(n, mesh.indices[at.prim as usize], at.b1, at.b2));
    pose_on_triangle::<T>(mesh, pl, corners, ns, mesh_tangent::<T>(mesh, at), at)
}

/// Posing on a deformed mesh's triangle as it is at the address's time (`Deformation::corners`).
fn pose_deformed<T: Posed>(mesh: &TriangleMesh, pl: &Placement, corners: Corners, at: Address) -> T {
    let ns = corners.normals.filter(|_| T::SHADING).map(|n| barycentric(n.map(Vec3A::from), at.b1, at.b2));
    let tangent = corners.tangents.filter(|_| T::SHADING).map(|t| barycentric(t, at.b1, at.b2));
    pose_on_triangle::<T>(mesh, pl, corners.positions.map(Vec3A::from), ns, tangent, at)
}

/// The object-space tangent (xyz) and handedness (w) of the mesh at the address, where it has
/// tangents and the point is shaded.
#[inline(always)]
fn mesh_tangent<T: Posed>(mesh: &TriangleMesh, at: Address) -> Option<Vec4> {
    mesh.tangents.as_deref().filter(|_| T::SHADING).map(|t| barycentric(mesh.indices[at.prim as usize].map(|i| t[i as usize]), at.b1, at.b2))
}

/// Posing on an object-space triangle with corners `[p0, p1, p2]`, its interpolated shading
/// normal `ns` and tangent (object space, where there are), through the placement.
#[inline(always)]
fn pose_on_triangle<T: Posed>(mesh: &TriangleMesh, pl: &Placement, [p0, p1, p2]: [Vec3A; 3], ns: Option<Vec3A>, tangent: Option<Vec4>, at: Address) -> T {
    let o2w = &pl.object_to_world;
    let b0 = 1.0 - at.b1 - at.b2;
    let (w0, w1, w2) = (p0 * b0, p1 * at.b1, p2 * at.b2);
    let p_obj = w0 + w1 + w2;
    // Interpolation error, plus what the ray-triangle test itself cannot resolve: it decides the
    // side of the plane only to within its rounding, which grows with |o − p0| and so with the
    // triangle's edges (pbrt rejects such hits inside its test; here the offset clears them).
    let err_obj = (w0.abs() + w1.abs() + w2.abs()) * gamma(7) + ((p1 - p0).abs() + (p2 - p0).abs()) * gamma(8);
    let p = o2w.transform_point3a(p_obj);
    // |M|·e + (|M|·|p| + |t|)·γ3, with the two products folded into one.
    let p_error = pl.abs_linear * (err_obj + p_obj.abs() * gamma(3)) + pl.abs_translation * gamma(3);
    let ns = ns.map(|n| pl.normal_matrix * n);
    shade::<T>(mesh, pl, p, p_error, world_face(pl, [p0, p1, p2]), ns, tangent, at)
}

/// The vertex values `v` at barycentrics (b1, b2) of the triangle with vertices `idx`.
#[inline(always)]
pub(crate) fn interpolate<T: Copy + Into<Vec3A>>(v: &[T], idx: [u32; 3], b1: f32, b2: f32) -> Vec3A {
    barycentric(idx.map(|i| v[i as usize].into()), b1, b2)
}

/// The corner values `[a, b, c]` blended at barycentrics (b1, b2).
#[inline(always)]
pub(crate) fn barycentric<T: Copy + Mul<f32, Output = T> + Add<Output = T>>([a, b, c]: [T; 3], b1: f32, b2: f32) -> T {
    a * (1.0 - b1 - b2) + b * b1 + c * b2
}

/// The rest of posing, whichever route placed the point and interpolated the world shading
/// normal `ns` (unnormalised; `None` without one) and the object-space tangent: its unit
/// normal, the world tangent and uv.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn shade<T: Posed>(mesh: &TriangleMesh, pl: &Placement, p: Vec3A, p_error: Vec3A, face: Vec4, ns: Option<Vec3A>, tangent: Option<Vec4>, at: Address) -> T {
    let Address { instance, prim, b1, b2, time, material } = at;
    let b0 = 1.0 - b1 - b2;
    // The triangle's vertex indices are read only by the attributes that need them: a flat,
    // untextured mesh (normals dropped, no uv) poses without that dependent load.
    let corners = || mesh.indices[prim as usize].map(|i| i as usize);
    let (ng, area2) = (Vec3A::from_vec4(face), face.w);
    let ns = match ns {
        Some(w) => {
            let l = w.length();
            if l > 0.0 && l.is_finite() {
                let w = w / l;
                if w.dot(ng) < 0.0 {
                    -w
                } else {
                    w
                }
            } else {
                ng
            }
        }
        None => ng,
    };
    let uv = match &mesh.uvs {
        Some(t) => {
            let [i0, i1, i2] = corners();
            t[i0] * b0 + t[i1] * b1 + t[i2] * b2
        }
        None => Vec2::new(b1, b2),
    };
    let tangent = tangent.map(|tv| {
        // The bitangent is an object-space direction too, so a mirroring turns it with the
        // tangent, while the cross product of the transformed normal and tangent does not.
        let handedness = if (tv.w < 0.0) != pl.mirrors { -1.0 } else { 1.0 };
        (pl.object_to_world.transform_vector3(tv.truncate()), handedness)
    });
    let g = GeometricPoint { p: p.into(), p_error: p_error.into(), ng: ng.into(), uv, instance, prim, b1, b2, material, triangle_area: 0.5 * area2 };
    T::assemble(g, time, ns, tangent)
}

impl SurfacePoint {
    /// The point without its shading frame (as an emitter point, for light densities and records).
    #[inline]
    pub fn geometric(&self) -> GeometricPoint {
        let SurfacePoint { p, p_error, ng, uv, instance, prim, b1, b2, material, triangle_area, .. } = *self;
        GeometricPoint { p, p_error, ng, uv, instance, prim, b1, b2, material, triangle_area }
    }

    /// The ray-origin rule at this point (see [`Offset`]); to spawn several rays from one point,
    /// take it once.
    #[inline]
    pub fn offset(&self) -> Offset {
        Offset::new(self.p, self.p_error, self.ng)
    }

    #[inline]
    pub fn spawn_ray(&self, w: Vec3) -> Ray {
        self.offset().ray(w, self.time)
    }

    #[inline]
    pub fn spawn_ray_to_surface(&self, other: &SurfacePoint) -> Ray {
        self.offset().segment_to_surface(&other.offset(), self.time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::animation::Motion;
    use crate::geometry::accel::Instance;
    use crate::math::{Affine3A, Quat};
    use glam::DVec3;
    use crate::rng::SequentialRng;

    fn v(rng: &mut SequentialRng) -> Vec3 {
        Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5)
    }

    /// A static instance of random small triangles with vertex normals, rotated, scaled
    /// unevenly and moved `far` from the origin, so it is flattened and posed on world triangles.
    fn placed_soup(far: f32, rng: &mut SequentialRng) -> Accel {
        let mut positions = Vec::new();
        for _ in 0..200 {
            let c = v(rng) * 4.0;
            positions.extend([c + v(rng) * 0.2, c + v(rng) * 0.2, c + v(rng) * 0.2]);
        }
        let indices = (0..200).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        let mut mesh = TriangleMesh::new("soup", positions, indices);
        mesh.normals = Some((0..600).map(|_| v(rng).normalize()).collect());
        let place = Affine3A::from_scale_rotation_translation(
            Vec3::new(3.0, 0.7, 1.3),
            Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7),
            Vec3::new(far, -0.37 * far, 0.61 * far),
        );
        let instance = Instance::new("soup", 0, 0, Motion::fixed(place));
        Accel::new(vec![mesh], vec![instance])
    }

    /// The exact transform of the address's object-space point, in f64 (exact barycentric b0).
    fn exact_point(accel: &Accel, prim: u32, b1: f32, b2: f32) -> DVec3 {
        let o2w = accel.fixed(0).unwrap().object_to_world;
        let m = glam::DMat3::from_cols(o2w.matrix3.x_axis.as_dvec3(), o2w.matrix3.y_axis.as_dvec3(), o2w.matrix3.z_axis.as_dvec3());
        let [p0, p1, p2] = accel.meshes[0].vertices(prim as usize).map(|p| p.as_dvec3());
        let (b1, b2) = (b1 as f64, b2 as f64);
        m * (p0 + (p1 - p0) * b1 + (p2 - p0) * b2) + o2w.translation.as_dvec3()
    }

    fn within(p: Vec3, centre: DVec3, box_: Vec3) -> bool {
        (p.as_dvec3() - centre).abs().cmple(box_.as_dvec3()).all()
    }

    /// glTF turns the front-face winding to clockwise under a mirroring transform, so the posed
    /// front face of a mirrored mesh is where the normal matrix carries the object-space front,
    /// on both posing routes (flattened static, and moving through the object-space mesh): a
    /// mirrored closed mesh keeps its front faces outside. Unmirrored ones are checked alike.
    #[test]
    fn mirrored_instances_keep_their_front_faces() {
        use crate::animation::{NodeGraph, NodeMotion, Track, Interpolation};
        let mut rng = SequentialRng::new(11);
        let mut positions = Vec::new();
        for _ in 0..50 {
            let c = v(&mut rng) * 4.0;
            positions.extend([c + v(&mut rng), c + v(&mut rng), c + v(&mut rng)]);
        }
        let indices: Vec<[u32; 3]> = (0..50).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        let mesh = TriangleMesh::new("soup", positions, indices);
        let (mut mirrored, mut kept) = (0, 0);
        for scale in [Vec3::new(-1.0, 1.0, 1.0), Vec3::new(2.0, -0.5, -3.0), Vec3::new(-1.0, -2.0, -1.5), Vec3::new(1.5, 1.0, 0.5)] {
            let place = Affine3A::from_scale_rotation_translation(scale, Quat::from_euler(glam::EulerRot::XYZ, 0.4, 1.2, -0.3), Vec3::new(1.0, -2.0, 3.0));
            let mut moving = NodeMotion::fixed("moving", place);
            let track = |a: Vec3, b: Vec3| Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![a, b] };
            moving.translation = Some(track(Vec3::new(1.0, -2.0, 3.0), Vec3::new(2.0, -2.0, 3.0)));
            moving.scale = Some(track(scale, scale * 1.5));
            let mut graph = NodeGraph::default();
            let leaf = graph.add(moving, None);
            let instances = vec![
                Instance::new("fixed", 0, 0, Motion::fixed(place)),
                Instance::new("moving", 0, 0, Motion::from_graph(&graph, leaf)),
            ];
            let accel = Accel::new(vec![mesh.clone()], instances);
            assert_eq!(accel.world_mesh(0).triangles.len(), 50, "the fixed instance is flattened");
            assert!(accel.fixed(1).is_none(), "the moving instance poses through its mesh");
            for (instance, time) in [(0u32, 0.0f64), (1, 0.0), (1, 0.7)] {
                let o2w = accel.instances[instance as usize].motion.at(time);
                let normal_matrix = o2w.matrix3.inverse().transpose();
                for prim in 0..50u32 {
                    let [p0, p1, p2] = mesh.vertices(prim as usize);
                    let front = Vec3::from(normal_matrix * Vec3A::from((p1 - p0).cross(p2 - p0))).normalize();
                    let ng = accel.pose(instance, prim, 0.3, 0.3, time).ng;
                    assert!(ng.dot(front) > 0.999, "scale {scale:?}, instance {instance} at {time}: front {front:?}, posed {ng:?}");
                    if o2w.matrix3.determinant() < 0.0 {
                        mirrored += 1;
                    } else {
                        kept += 1;
                    }
                }
            }
        }
        assert!(mirrored >= 300 && kept >= 150, "{mirrored} mirrored and {kept} kept triangles checked");
    }

    /// Flattened static instances pose on precomputed world triangles; instances that move pose
    /// through the object-space mesh. For the same address both routes give the same face, uv
    /// and shading normal (to rounding), and points that differ only by rounding: each route's
    /// error box holds the exact point and the other route's point.
    #[test]
    fn world_triangles_pose_as_the_object_space_route() {
        let mut rng = SequentialRng::new(5);
        for far in [0.0f32, 1e3, 3e4] {
            let accel = placed_soup(far, &mut rng);
            assert_eq!(accel.world_mesh(0).triangles.len(), 200, "the instance is not flattened");
            let (mut differ, mut widest) = (0, 0.0f32);
            for _ in 0..20_000 {
                let prim = (rng.next_u64() % 200) as u32;
                let (mut b1, mut b2) = (rng.next_f32(), rng.next_f32());
                if b1 + b2 > 1.0 {
                    (b1, b2) = (1.0 - b1, 1.0 - b2);
                }
                let at = Address { instance: 0, prim, b1, b2, time: 0.0, material: 0 };
                let fast = accel.pose(0, prim, b1, b2, 0.0);
                let object = pose_on_mesh::<SurfacePoint>(&accel.meshes[0], accel.fixed(0).unwrap(), at);
                let exact = exact_point(&accel, prim, b1, b2);
                for (name, a, b) in [("world", &fast, &object), ("object", &object, &fast)] {
                    assert!(within(a.p, exact, a.p_error), "far {far}: {name} box {:?} around {:?} misses the exact {exact:?}", a.p_error, a.p);
                    assert!(within(b.p, a.p.as_dvec3(), a.p_error), "far {far}: {name} box {:?} around {:?} misses {:?}", a.p_error, a.p, b.p);
                }
                assert_eq!((fast.ng, fast.triangle_area, fast.uv), (object.ng, object.triangle_area, object.uv));
                assert!((fast.frame.n - object.frame.n).abs().max_element() < 1e-5, "{:?} {:?}", fast.frame.n, object.frame.n);
                differ += (fast.p != object.p) as u32;
                widest = widest.max((fast.p_error / object.p_error).max_element());
            }
            // Rounding does differ between the routes, and the world route's box stays of the
            // object route's size (up to 1.67× far from the origin, where the corners' rounding
            // dominates).
            assert!(differ > 100, "far {far}: only {differ} points differ");
            assert!(widest < 2.0, "far {far}: world box up to {widest}× the object box");
        }
    }
}
