//! Triangle meshes in object space with their own BVH.

use super::surface::{barycentric, interpolate};
use super::tri4::PackedBvh;
use crate::math::{Aabb, Vec2, Vec3};

/// The sine of the largest angle between a vertex normal and its face's normal that still counts
/// as flat: 1e-5 rad, far below what shading can show and above f32 rounding of unit vectors.
const FLAT_SINE: f32 = 1e-5;

#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (object space), if the file has them.
    pub normals: Option<Vec<Vec3>>,
    pub uvs: Option<Vec<Vec2>>,
    /// TEXCOORD_1, if the file has it (textures may read either set).
    pub uvs1: Option<Vec<Vec2>>,
    /// Per-vertex tangents (xyz) with handedness (w), for normal maps.
    pub tangents: Option<Vec<glam::Vec4>>,
    /// Per-vertex colours (COLOR_0, linear RGB), multiplying the material's base colour.
    pub colors: Option<Vec<Vec3>>,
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

    /// TEXCOORD_1 at barycentrics (b1, b2) of triangle `prim`, where the mesh has it.
    #[inline]
    pub fn uv1_at(&self, prim: u32, b1: f32, b2: f32) -> Option<Vec2> {
        let uvs = self.uvs1.as_deref()?;
        Some(barycentric(self.indices[prim as usize].map(|i| uvs[i as usize]), b1, b2))
    }

    /// The vertex colour at barycentrics (b1, b2) of triangle `prim`, where the mesh has them.
    #[inline]
    pub fn color_at(&self, prim: u32, b1: f32, b2: f32) -> Option<Vec3> {
        let colors = self.colors.as_deref()?;
        Some(interpolate(colors, self.indices[prim as usize], b1, b2).into())
    }

    pub fn triangle_bounds(&self, prim: usize) -> Aabb {
        Aabb::from_triangle(self.vertices(prim))
    }

    pub fn bounds(&self) -> Aabb {
        self.bvh.tree.bounds()
    }

    /// Forgets vertex normals that only repeat each triangle's face normal (flat-shaded meshes,
    /// as exporters write them): posing then takes the face normal as the shading normal, which
    /// is what interpolating them gives (up to rounding), without reading and normalising them
    /// at every hit.
    pub fn drop_flat_normals(&mut self) {
        let Some(normals) = &self.normals else { return };
        let flat = (0..self.triangle_count()).all(|prim| {
            let [a, b, c] = self.vertices(prim);
            let face = (b - a).cross(c - a).normalize_or_zero();
            // Both orientations: posing turns the shading normal to the face's side anyway.
            face != Vec3::ZERO && self.indices[prim].iter().all(|&v| normals[v as usize].cross(face).length_squared() <= FLAT_SINE * FLAT_SINE)
        });
        if flat {
            self.normals = None;
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(normals: [Vec3; 4]) -> TriangleMesh {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        let mut m = TriangleMesh::new("quad", positions, vec![[0, 1, 2], [0, 2, 3]]);
        m.normals = Some(normals.to_vec());
        m
    }

    #[test]
    fn only_normals_that_repeat_the_face_are_dropped() {
        let mut flat = quad([Vec3::Z, Vec3::Z, -Vec3::Z, Vec3::Z]);
        flat.drop_flat_normals();
        assert!(flat.normals.is_none(), "face normals of either orientation carry nothing");
        // One vertex normal tilted by 1e-3 rad: smooth shading that must be kept.
        let tilted = Vec3::new(1e-3, 0.0, 1.0).normalize();
        let mut smooth = quad([Vec3::Z, Vec3::Z, Vec3::Z, tilted]);
        smooth.drop_flat_normals();
        assert!(smooth.normals.is_some());
    }
}
