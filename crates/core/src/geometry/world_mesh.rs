//! What posing needs of an instance that never moves, kept in world space: the flattened BVH
//! tests rays against these very corners, so a point posed on them is an interpolation, with no
//! object-to-world products at each hit or light sample.

use std::sync::Arc;

use super::mesh::TriangleMesh;
use super::placement::Placement;
use super::surface::world_face;
use crate::math::{gamma, Vec3, Vec3A, Vec4};

/// A flattened instance's mesh in world space, as far as posing reads it. Shared, not copied,
/// by the structures of the same scene frozen over a shutter.
#[derive(Clone, Debug, Default)]
pub(crate) struct WorldMesh {
    pub triangles: Arc<[WorldTriangle]>,
    /// Vertex normals through the normal matrix, not renormalised: interpolating them gives the
    /// direction that interpolating in object space and then transforming gives.
    pub normals: Option<Arc<[Vec3A]>>,
}

impl WorldMesh {
    /// `mesh` placed by `pl`, whose triangles' world corners the flattened BVH holds as `corners`.
    pub fn new(mesh: &TriangleMesh, pl: &Placement, corners: &[[Vec3; 3]]) -> WorldMesh {
        WorldMesh {
            triangles: corners.iter().enumerate().map(|(prim, &world)| WorldTriangle::new(pl, mesh.vertices(prim), world)).collect(),
            normals: mesh.normals.as_ref().map(|n| n.iter().map(|&v| pl.normal_matrix * Vec3A::from(v)).collect()),
        }
    }
}

/// One cache line per triangle. The spare fourth lanes of the corner and edges hold the constant
/// part of the error bound (`point`), so a light sample reads nothing else.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct WorldTriangle {
    /// xyz: world corner p0 of the flattened BVH's triangle; w: error constant x.
    pub p0: Vec4,
    /// xyz: world edge p1 − p0, rounded as the flattened BVH rounds it; w: error constant y.
    pub e1: Vec4,
    /// xyz: world edge p2 − p0; w: error constant z.
    pub e2: Vec4,
    /// Front-face normal and doubled area (`world_face`, as the object-space route gets them).
    pub face: Vec4,
}

impl WorldTriangle {
    /// The triangle with object-space corners `corners` placed by `pl` at world corners `world`
    /// (`pl.object_to_world.transform_point3` of them).
    pub fn new(pl: &Placement, corners: [Vec3; 3], world: [Vec3; 3]) -> WorldTriangle {
        let [q0, q1, q2] = world.map(Vec3A::from);
        let (e1, e2) = (q1 - q0, q2 - q0);
        // How far the rounded world corners can lie from the exact image of the object-space
        // corners: glam sums x·m0 + y·m1 + z·m2 + t left to right, so the first products go through
        // four roundings and t through one. Barycentrics of a point add up to at most 1 + 2ε, so
        // one more γ each bounds the interpolated displacement.
        let displacement = corners
            .map(|v| pl.abs_linear * Vec3A::from(v).abs() * gamma(5))
            .into_iter()
            .fold(Vec3A::ZERO, Vec3A::max)
            + pl.abs_translation * gamma(2);
        // The ray-triangle test's own uncertainty, γ8 of the edges as on the object-space route but
        // in world space where these triangles are tested, plus γ1 for the rounding of the edges,
        // which moves p1 and p2 off the exactly transformed corners.
        let c = displacement + (e1.abs() + e2.abs()) * gamma(9);
        WorldTriangle {
            p0: q0.extend(c.x),
            e1: e1.extend(c.y),
            e2: e2.extend(c.z),
            face: world_face(pl, corners.map(Vec3A::from)),
        }
    }

    /// The point at barycentrics (b1, b2) and its error bound.
    ///
    /// The bound is conservative with respect to both surfaces that matter: the triangle the rays
    /// are tested against (p0 + b1·e1 + b2·e2 with these rounded values) and the exact transform
    /// of the object-space point, which is the address's truth and what the object-space route
    /// approximates. Against the first, p = p0 + (b1·e1 + b2·e2) rounds each edge term three
    /// times and p0 once, within γ3·(|p0| + |b1·e1| + |b2·e2|). The second is at most the
    /// corner displacement plus the edges' rounding away from the first, in the constant term,
    /// which also holds the ray test's uncertainty that every offset must clear.
    ///
    /// `triangle_point` is the same on loose vectors.
    #[inline(always)]
    pub fn point(&self, b1: f32, b2: f32) -> (Vec3A, Vec3A) {
        let (p0, e1, e2) = (Vec3A::from_vec4(self.p0), Vec3A::from_vec4(self.e1), Vec3A::from_vec4(self.e2));
        let (w1, w2) = (e1 * b1, e2 * b2);
        let p = p0 + (w1 + w2);
        let constant = Vec3A::new(self.p0.w, self.e1.w, self.e2.w);
        (p, (p0.abs() + w1.abs() + w2.abs()) * gamma(3) + constant)
    }
}

/// `WorldTriangle::point` on the triangle's values as loose vectors (the corner, edges and error
/// constant, as vector lanes hold them): the same operations, so the same bits.
#[inline(always)]
pub(crate) fn triangle_point(p0: Vec3, e1: Vec3, e2: Vec3, constant: Vec3, b1: f32, b2: f32) -> (Vec3, Vec3) {
    let (w1, w2) = (e1 * b1, e2 * b2);
    let p = p0 + (w1 + w2);
    (p, (p0.abs() + w1.abs() + w2.abs()) * gamma(3) + constant)
}
