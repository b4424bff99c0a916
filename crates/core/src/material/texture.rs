//! Image textures: linear RGBA float texels, bilinear lookup with glTF wrap modes.

use crate::math::{Affine2, Mat2, Vec2, Vec4};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    Clamp,
    Mirror,
}

#[derive(Clone, Debug)]
pub struct Texture {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Row 0 at the top (v = 0), linear values (sRGB colour textures are decoded on import).
    pub texels: Vec<Vec4>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
}

/// A point's texture coordinates: TEXCOORD_0 and TEXCOORD_1 (TEXCOORD_0 again where the mesh
/// has no second set).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexCoords(pub [Vec2; 2]);

impl From<Vec2> for TexCoords {
    /// One set, read by references to either.
    fn from(uv: Vec2) -> Self {
        TexCoords([uv, uv])
    }
}

/// A texture reference from a material: which texture, which UV set, and the affine map from
/// the mesh's texture coordinates to the texture's (glTF KHR_texture_transform; identity
/// without it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    pub texture: usize,
    pub tex_coord: u32,
    pub transform: Affine2,
}

impl TextureRef {
    /// Texture `texture` through TEXCOORD_0, untransformed.
    pub fn new(texture: usize) -> Self {
        TextureRef { texture, tex_coord: 0, transform: Affine2::IDENTITY }
    }

    /// KHR_texture_transform's map: uv' = T(offset) · R(rotation) · S(scale) · uv, where R has
    /// the rows (cos, sin) and (−sin, cos): counter-clockwise on the image, whose v runs down.
    /// (The extension's GLSL lists R's entries in that order; read as GLSL's column-major
    /// constructor they would turn it the other way, which Khronos's TextureTransformTest
    /// sample marks as wrong.)
    pub fn uv_transform(offset: Vec2, rotation: f32, scale: Vec2) -> Affine2 {
        let (sin, cos) = rotation.sin_cos();
        let rotate = Mat2::from_cols(Vec2::new(cos, -sin), Vec2::new(sin, cos));
        Affine2::from_mat2_translation(rotate * Mat2::from_diagonal(scale), offset)
    }

    /// The texel at the mesh's texture coordinates `uv` (the set this reference reads; TEXCOORD_0
    /// for sets beyond the second); `None` where the texture is missing or empty, or the texel is
    /// not finite, so that the material falls back to its factors.
    #[inline]
    pub fn texel(&self, textures: &[Texture], uv: impl Into<TexCoords>) -> Option<Vec4> {
        let uv = uv.into().0[(self.tex_coord == 1) as usize];
        let t = textures.get(self.texture)?;
        if t.width == 0 || t.height == 0 || t.texels.len() < (t.width as usize) * (t.height as usize) {
            return None;
        }
        let v = t.lookup(self.transform.transform_point2(uv));
        v.is_finite().then_some(v)
    }
}

fn wrap(i: i64, n: u32, mode: Wrap) -> usize {
    let n = n as i64;
    let r = match mode {
        Wrap::Clamp => i.clamp(0, n - 1),
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::Mirror => {
            let p = i.rem_euclid(2 * n);
            if p < n {
                p
            } else {
                2 * n - 1 - p
            }
        }
    };
    r as usize
}

impl Texture {
    pub fn texel(&self, x: i64, y: i64) -> Vec4 {
        let xi = wrap(x, self.width, self.wrap_s);
        let yi = wrap(y, self.height, self.wrap_t);
        self.texels[yi * self.width as usize + xi]
    }

    /// Bilinear lookup at texture coordinates (u, v) as glTF defines them (v down the image).
    pub fn lookup(&self, uv: Vec2) -> Vec4 {
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let a = self.texel(x0, y0).lerp(self.texel(x0 + 1, y0), fx);
        let b = self.texel(x0, y0 + 1).lerp(self.texel(x0 + 1, y0 + 1), fx);
        a.lerp(b, fy)
    }
}
