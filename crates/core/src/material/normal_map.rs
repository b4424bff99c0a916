//! Normal maps (glTF normalTexture): a texture of tangent-space normals that bends the shading
//! frame at a point; the BSDF is then evaluated in the bent frame.

use crate::math::{Frame, Vec3, Vec4};

/// The shading frame bent by a normal-map texel (linear RGB, each channel mapping [0, 1] to
/// [−1, 1]; +X along the frame's tangent `s`, +Y along its bitangent `t`, +Z its normal), with
/// X and Y scaled by `scale` as glTF's normalTexture.scale says. A texel that gives no
/// direction, or one below the geometric surface (`ng`), leaves the frame as it is: no shading
/// normal may face away from the side of the surface it shades.
pub fn bend(frame: &Frame, ng: Vec3, texel: Vec4, scale: f32) -> Frame {
    let local = Vec3::new((2.0 * texel.x - 1.0) * scale, (2.0 * texel.y - 1.0) * scale, 2.0 * texel.z - 1.0);
    let Some(n) = frame.to_world(local).try_normalize() else { return *frame };
    if n.dot(ng) <= 0.0 {
        return *frame;
    }
    let handedness = frame.n.cross(frame.s).dot(frame.t).signum();
    Frame::from_normal_tangent(n, frame.s, handedness)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texel(n: Vec3) -> Vec4 {
        (n * 0.5 + Vec3::splat(0.5)).extend(1.0)
    }

    #[test]
    fn the_flat_texel_keeps_the_frame_and_others_tilt_along_tangent_and_bitangent() {
        let frame = Frame::from_normal_tangent(Vec3::Z, Vec3::X, 1.0);
        let flat = bend(&frame, Vec3::Z, texel(Vec3::Z), 1.0);
        assert!((flat.n - Vec3::Z).length() < 1e-6 && (flat.s - Vec3::X).length() < 1e-6);
        let (s, c) = 30f32.to_radians().sin_cos();
        let tilted_x = bend(&frame, Vec3::Z, texel(Vec3::new(s, 0.0, c)), 1.0);
        assert!((tilted_x.n - Vec3::new(s, 0.0, c)).length() < 1e-5, "{}", tilted_x.n);
        // A left-handed frame (bitangent −Y): the map's +Y follows the bitangent.
        let left = Frame::from_normal_tangent(Vec3::Z, Vec3::X, -1.0);
        let tilted_y = bend(&left, Vec3::Z, texel(Vec3::new(0.0, s, c)), 1.0);
        assert!((tilted_y.n - Vec3::new(0.0, -s, c)).length() < 1e-5, "{}", tilted_y.n);
        assert!(tilted_y.n.cross(tilted_y.s).dot(tilted_y.t) < 0.0, "the bent frame keeps its handedness");
        // scale multiplies X and Y before normalising.
        let scaled = bend(&frame, Vec3::Z, texel(Vec3::new(s, 0.0, c)), 0.5);
        let want = Vec3::new(0.5 * s, 0.0, c).normalize();
        assert!((scaled.n - want).length() < 1e-5, "{}", scaled.n);
    }

    #[test]
    fn a_texel_below_the_surface_leaves_the_frame() {
        let frame = Frame::from_normal_tangent(Vec3::Z, Vec3::X, 1.0);
        let below = bend(&frame, Vec3::Z, texel(Vec3::new(0.0, 0.6, -0.8)), 1.0);
        assert_eq!(below.n, Vec3::Z);
    }
}
