"""The glTF 2.0 metallic-roughness BRDF as a Mitsuba 3 BSDF plugin (``gltf_metallic_roughness``).

Mitsuba has no BSDF that is glTF's model: its ``principled`` is Disney's, its ``roughplastic``
a layered model, and its microfacet models use the separable Smith term. This plugin evaluates
the model as the glTF specification's appendix B writes it, from the formulas alone (no code
shared with pathsweep's Rust core), so that Mitsuba's integrator can render references of the
materials real files use most:

    f = (1 - metallic) * dielectric + metallic * metal
    dielectric = (1 - s * max(F_d)) * base_color / pi + s * F_d * specular
    metal = specular * (base_color + (1 - base_color) * (1 - |V.H|)^5)
    F_d = F0 + (1 - F0) * (1 - |V.H|)^5,   F0 = min(((ior - 1) / (ior + 1))^2 * specular_color, 1)
    specular = D * G2 / (4 |N.L| |N.V|),   GGX D with alpha = roughness^2,
               G2 = 1 / (1 + Lambda(V) + Lambda(L)) (height-correlated Smith)

where s and specular_color are KHR_materials_specular's specularFactor and specularColorFactor
(1 and white without the extension, when F_d is grey and the mix is the core specification's),
times its specularTexture (A) and specularColorTexture (sRGB) where given.
The base colour may be a texture (``base_color``, times the factor) and so may roughness and
metallic (``metallic_roughness``: its G and B channels times the factors), as glTF's
baseColorTexture and metallicRoughnessTexture are. It is one-sided (black from behind), as
glTF's opaque materials are unless doubleSided (wrap it in ``twosided`` then). Directions
are sampled from a mixture of the cosine-weighted hemisphere and GGX normals (D cos theta_h),
half and half; any density is correct, this one keeps the variance of glossy lobes moderate.
A roughness factor of 0 (a delta lobe) is not supported.

Call :func:`register` after choosing a variant.
"""

from __future__ import annotations

import math

PLUGIN = "gltf_metallic_roughness"
_registered: set[str] = set()


def register() -> None:
    """Register the plugin for the current Mitsuba variant (once per variant)."""
    import drjit as dr
    import mitsuba as mi

    if mi.variant() in _registered:
        return

    class GltfMetallicRoughness(mi.BSDF):
        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            self.base_factor = mi.Color3f(*(float(props.get(f"base_color_{c}", 1.0)) for c in "rgb"))
            self.base_texture = props.get("base_color", None)
            self.metallic_factor = mi.Float(props.get("metallic", 1.0))
            self.roughness_factor = float(props.get("roughness", 1.0))
            self.mr_texture = props.get("metallic_roughness", None)
            if self.roughness_factor <= 0.0:
                raise ValueError("gltf_metallic_roughness: roughness 0 (a delta lobe) is not supported")
            ior = float(props.get("ior", 1.5))
            self.f0_ior = ((ior - 1.0) / (ior + 1.0)) ** 2
            self.specular_color = mi.Color3f(*(float(props.get(f"specular_color_{c}", 1.0)) for c in "rgb"))
            self.specular_color_texture = props.get("specular_color_texture", None)
            self.specular = mi.Float(props.get("specular", 1.0))
            self.specular_texture = props.get("specular_texture", None)  # the weight in R (all channels)
            flags = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide
            self.m_components = [flags]
            self.m_flags = flags

        def _params(self, si, active):
            """Base colour, metallic, GGX alpha, the specular weight and the dielectric F0 at the
            shading point."""
            base = self.base_factor
            if self.base_texture is not None:
                base = base * self.base_texture.eval(si, active)
            metallic, roughness = self.metallic_factor, mi.Float(self.roughness_factor)
            if self.mr_texture is not None:
                texel = self.mr_texture.eval(si, active)
                roughness, metallic = roughness * texel.y, metallic * texel.z
            specular, tint = self.specular, self.specular_color
            if self.specular_texture is not None:
                specular = specular * self.specular_texture.eval(si, active).x
            if self.specular_color_texture is not None:
                tint = tint * self.specular_color_texture.eval(si, active)
            f0 = dr.minimum(self.f0_ior * tint, 1.0)
            return base, metallic, roughness * roughness, specular, f0

        @staticmethod
        def _lambda(alpha, cos_theta):
            cos2 = cos_theta * cos_theta
            tan2 = dr.maximum(1.0 - cos2, 0.0) / dr.maximum(cos2, 1e-12)
            return 0.5 * (dr.sqrt(1.0 + alpha * alpha * tan2) - 1.0)

        @staticmethod
        def _d(alpha, cos_h):
            a2 = alpha * alpha
            t = cos_h * cos_h * (a2 - 1.0) + 1.0
            return a2 / (dr.pi * t * t)

        def _value(self, params, wi, wo):
            base, metallic, alpha, specular_weight, f0 = params
            n_v, n_l = mi.Frame3f.cos_theta(wi), mi.Frame3f.cos_theta(wo)
            h = dr.normalize(wi + wo)
            v_h = dr.abs(dr.dot(wi, h))
            g2 = 1.0 / (1.0 + self._lambda(alpha, n_v) + self._lambda(alpha, n_l))
            specular = self._d(alpha, mi.Frame3f.cos_theta(h)) * g2 / (4.0 * n_v * n_l)
            schlick = (1.0 - v_h) ** 5
            f_d = f0 + (1.0 - f0) * schlick
            weight = specular_weight * f_d
            strongest = dr.maximum(dr.maximum(weight.x, weight.y), weight.z)
            dielectric = (1.0 - strongest) * base * dr.inv_pi + weight * specular
            metal = specular * (base + (1.0 - base) * schlick)
            f = (1.0 - metallic) * dielectric + metallic * metal
            return f * n_l, (n_v > 0.0) & (n_l > 0.0)

        def _pdf(self, params, wi, wo):
            alpha = params[2]
            h = dr.normalize(wi + wo)
            cos_h = mi.Frame3f.cos_theta(h)
            ggx = self._d(alpha, cos_h) * cos_h / (4.0 * dr.abs(dr.dot(wo, h)))
            diffuse = dr.maximum(mi.Frame3f.cos_theta(wo), 0.0) * dr.inv_pi
            return 0.5 * diffuse + 0.5 * ggx

        def sample(self, ctx, si, sample1, sample2, active):
            wi = si.wi
            params = self._params(si, active)
            alpha = params[2]
            # One of the two strategies by sample1; GGX normals by inverting D cos: tan^2 = a^2 u / (1 - u).
            cosine = mi.warp.square_to_cosine_hemisphere(sample2)
            u = sample2.x
            tan2 = alpha * alpha * u / dr.maximum(1.0 - u, 1e-12)
            cos_h = dr.rsqrt(1.0 + tan2)
            sin_h = dr.sqrt(dr.maximum(1.0 - cos_h * cos_h, 0.0))
            phi = 2.0 * dr.pi * sample2.y
            h = mi.Vector3f(sin_h * dr.cos(phi), sin_h * dr.sin(phi), cos_h)
            mirrored = 2.0 * dr.dot(wi, h) * h - wi
            wo = dr.select(sample1 < 0.5, cosine, mirrored)
            bs = dr.zeros(mi.BSDFSample3f)
            bs.wo = wo
            bs.pdf = self._pdf(params, wi, wo)
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
            bs.sampled_component = mi.UInt32(0)
            value, ok = self._value(params, wi, wo)
            ok &= active & (bs.pdf > 0.0)
            return bs, dr.select(ok, value / bs.pdf, mi.Color3f(0.0))

        def eval(self, ctx, si, wo, active):
            value, ok = self._value(self._params(si, active), si.wi, wo)
            return dr.select(ok & active, value, mi.Color3f(0.0))

        def pdf(self, ctx, si, wo, active):
            ok = active & (mi.Frame3f.cos_theta(si.wi) > 0.0) & (mi.Frame3f.cos_theta(wo) > 0.0)
            return dr.select(ok, self._pdf(self._params(si, active), si.wi, wo), 0.0)

        def eval_pdf(self, ctx, si, wo, active):
            return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

        def traverse(self, callback):
            pass

        def to_string(self):
            return f"GltfMetallicRoughness[roughness={self.roughness_factor}, metallic={self.metallic_factor}]"

    mi.register_bsdf(PLUGIN, lambda props: GltfMetallicRoughness(props))
    _registered.add(mi.variant())


def bsdf_dict(
    base_color, metallic: float, roughness: float, ior: float, base_texture=None, metallic_roughness=None,
    specular: float = 1.0, specular_color=(1.0, 1.0, 1.0), specular_texture=None, specular_color_texture=None,
) -> dict:  # fmt: skip
    """The plugin's scene-dictionary entry (call :func:`register` before ``mi.load_dict``).

    ``base_texture`` and ``metallic_roughness``: Mitsuba ``bitmap`` dictionaries (sRGB and
    linear) or None; ``specular``, ``specular_color``: KHR_materials_specular's factors, and its
    textures as bitmaps (``specular_texture``: the weight, linear, in its red channel;
    ``specular_color_texture``: sRGB).
    """
    if not (0.0 < roughness <= 1.0) or not math.isfinite(ior):
        raise ValueError(f"roughness {roughness} / ior {ior}")
    r, g, b = (float(c) for c in base_color)
    tint = {f"specular_color_{c}": float(v) for c, v in zip("rgb", specular_color, strict=True)}
    textures = {
        "base_color": base_texture, "metallic_roughness": metallic_roughness,
        "specular_texture": specular_texture, "specular_color_texture": specular_color_texture,
    }  # fmt: skip
    return {
        **{key: value for key, value in textures.items() if value is not None},
        "type": PLUGIN,
        "base_color_r": r,
        "base_color_g": g,
        "base_color_b": b,
        "metallic": float(metallic),
        "roughness": float(roughness),
        "ior": float(ior),
        "specular": float(specular),
        **tint,
    }
