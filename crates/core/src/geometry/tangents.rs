//! Tangents for normal maps on meshes that come without them: MikkTSpace, which glTF names
//! (and which the tools that bake normal maps use), so a map looks as it was baked.

use super::mesh::TriangleMesh;
use crate::math::{Vec3, Vec4};

/// The mesh seen by the MikkTSpace generator: triangles with their corners' attributes, and a
/// per-vertex sum of the tangents it writes back (corners that share a vertex get the same one
/// unless the generator splits them at a seam the mesh did not split; then they are averaged).
struct Corners<'m> {
    mesh: &'m TriangleMesh,
    uvs: &'m [crate::math::Vec2],
    sums: Vec<Vec3>,
    handedness: Vec<f32>,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face][vert] as usize
    }
}

impl bevy_mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len()
    }

    fn num_vertices_of_face(&self, _: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        match &self.mesh.normals {
            Some(n) => n[self.vertex(face, vert)].to_array(),
            None => {
                let [a, b, c] = self.mesh.vertices(face);
                (b - a).cross(c - a).normalize_or_zero().to_array()
            }
        }
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        // glTF's v runs down the image, while a normal map's +Y (the bitangent) points up it,
        // as in the tools that bake them: the generator sees v turned upwards.
        let uv = self.uvs[self.vertex(face, vert)];
        [uv.x, 1.0 - uv.y]
    }

    fn set_tangent(&mut self, space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        let Some(space) = space else { return };
        let [x, y, z, w] = space.tangent_encoded();
        let v = self.vertex(face, vert);
        self.sums[v] += Vec3::new(x, y, z);
        self.handedness[v] += w;
    }
}

/// MikkTSpace tangents (xyz, handedness in w, as glTF's TANGENT) for a mesh with texture
/// coordinates; `None` without them. A vertex the generator gives no tangent (on degenerate
/// triangles with no neighbour) gets +X, which posing orthogonalises against its normal.
pub fn generate(mesh: &TriangleMesh) -> Option<Vec<Vec4>> {
    let uvs = mesh.uvs.as_deref()?;
    let n = mesh.positions.len();
    let mut corners = Corners { mesh, uvs, sums: vec![Vec3::ZERO; n], handedness: vec![0.0; n] };
    // The error type has no values: generation cannot fail.
    let _ = bevy_mikktspace::generate_tangents(&mut corners);
    let Corners { sums, handedness, .. } = corners;
    Some(
        sums.iter()
            .zip(&handedness)
            .map(|(&t, &w)| {
                let t = t.try_normalize().unwrap_or(Vec3::X);
                t.extend(if w < 0.0 { -1.0 } else { 1.0 })
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;

    /// A unit quad in the z = 0 plane facing +Z, its texture upright: u along +X, and glTF's v
    /// down the image, so along −Y.
    fn quad(uv_of: impl Fn(Vec3) -> Vec2) -> TriangleMesh {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        let mut m = TriangleMesh::new("quad", positions.clone(), vec![[0, 1, 2], [0, 2, 3]]);
        m.uvs = Some(positions.into_iter().map(uv_of).collect());
        m
    }

    #[test]
    fn an_upright_texture_gives_the_tangents_an_exporter_writes() {
        // Blender writes TANGENT (1, 0, 0, 1) here: the tangent along +u and the bitangent
        // cross(n, t)·w = +Y, up the image.
        let t = generate(&quad(|p| Vec2::new(p.x, 1.0 - p.y))).unwrap();
        for (i, v) in t.iter().enumerate() {
            assert!((*v - Vec4::new(1.0, 0.0, 0.0, 1.0)).length() < 1e-5, "vertex {i}: {v}");
        }
    }

    #[test]
    fn a_mirrored_texture_turns_the_handedness_and_a_rotated_one_the_tangent() {
        // u running along −X: the tangent follows it and the bitangent (still up) needs w = −1.
        let mirrored = generate(&quad(|p| Vec2::new(1.0 - p.x, 1.0 - p.y))).unwrap();
        for (i, v) in mirrored.iter().enumerate() {
            assert!((*v - Vec4::new(-1.0, 0.0, 0.0, -1.0)).length() < 1e-5, "vertex {i}: {v}");
        }
        // The texture turned a quarter: u runs along +Y, v down the image along +X.
        let rotated = generate(&quad(|p| Vec2::new(p.y, p.x))).unwrap();
        for (i, v) in rotated.iter().enumerate() {
            assert!((*v - Vec4::new(0.0, 1.0, 0.0, 1.0)).length() < 1e-5, "vertex {i}: {v}");
        }
    }

    #[test]
    fn no_texture_coordinates_no_tangents() {
        let m = TriangleMesh::new("tri", vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        assert!(generate(&m).is_none());
    }
}
