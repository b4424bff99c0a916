//! Triangle meshes in object space with their own BVH.

use super::tri4::PackedBvh;
use crate::math::{Aabb, Vec2, Vec3};

#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (object space), if the file has them.
    pub normals: Option<Vec<Vec3>>,
    pub uvs: Option<Vec<Vec2>>,
    /// Per-vertex tangents (xyz) with handedness (w), for normal maps.
    pub tangents: Option<Vec<glam::Vec4>>,
    pub indices: Vec<[u32; 3]>,
    pub bvh: PackedBvh,
}

/// A ray-triangle hit in the mesh's own space.
#[derive(Clone, Copy, Debug)]
pub struct TriangleHit {
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

impl TriangleMesh {
    pub fn new(name: impl Into<String>, positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Self {
        let mut m = TriangleMesh { name: name.into(), positions, indices, ..Default::default() };
        m.build_bvh();
        m
    }

    pub fn build_bvh(&mut self) {
        self.bvh = PackedBvh::build(self.indices.len(), |i| self.vertices(i as usize));
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    #[inline]
    pub fn vertices(&self, prim: usize) -> [Vec3; 3] {
        let [a, b, c] = self.indices[prim];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    pub fn triangle_bounds(&self, prim: usize) -> Aabb {
        Aabb::from_triangle(self.vertices(prim))
    }

    pub fn bounds(&self) -> Aabb {
        self.bvh.tree.bounds()
    }

    /// Object-space area of one triangle.
    pub fn triangle_area(&self, prim: usize) -> f32 {
        let [a, b, c] = self.vertices(prim);
        0.5 * (b - a).cross(c - a).length()
    }

    /// Closest hit with t in (0, t_max). Both faces are hit; sidedness is the material's business.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(u32, TriangleHit)> {
        self.bvh.intersect(o, d, t_max)
    }

    pub fn occluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        self.bvh.occluded(o, d, t_max)
    }
}

/// Möller–Trumbore, without back-face culling; t strictly inside (0, t_max).
#[inline(always)]
pub fn intersect_triangle([p0, p1, p2]: [Vec3; 3], o: Vec3, d: Vec3, t_max: f32) -> Option<TriangleHit> {
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let tv = o - p0;
    let b1 = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let qv = tv.cross(e1);
    let b2 = d.dot(qv) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv;
    if t > 0.0 && t < t_max {
        Some(TriangleHit { t, b1, b2 })
    } else {
        None
    }
}
