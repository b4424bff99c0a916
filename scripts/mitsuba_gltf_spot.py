"""The KHR_lights_punctual spot light as a Mitsuba 3 emitter plugin (``gltf_spot``).

Mitsuba's own ``spot`` falls off linearly in the angle between its beam width and its cutoff;
the glTF extension's spot falls off as the square of a ramp in the cosine (its specification's
implementation note):

    scale = 1 / max(0.001, cos(inner) - cos(outer)),   offset = -cos(outer) * scale
    attenuation = clamp(cos(theta) * scale + offset, 0, 1)^2

with intensity = colour x intensity in candela, which pathsweep reads as W/sr (no 683 factor),
as Mitsuba's point light reads its intensity. A delta position: the path tracer reaches it only
by next-event estimation. Written from the extension's text alone (no code shared with the Rust
core), so agreement checks pathsweep's spot light against an independent one.

Call :func:`register` after choosing a variant.
"""

from __future__ import annotations

import math

PLUGIN = "gltf_spot"
_registered: set[str] = set()


def register() -> None:
    """Registers the plugin for the current Mitsuba variant (once)."""
    import drjit as dr
    import mitsuba as mi

    if mi.variant() in _registered:
        return

    class GltfSpot(mi.Emitter):
        def __init__(self, props):
            mi.Emitter.__init__(self, props)
            self.m_flags = mi.EmitterFlags.DeltaPosition
            self.position = mi.ScalarPoint3f(*(float(props.get(f"position_{c}")) for c in "xyz"))
            self.axis = dr.normalize(mi.ScalarVector3f(*(float(props.get(f"axis_{c}")) for c in "xyz")))
            self.intensity = mi.Color3f(*(float(props.get(f"intensity_{c}")) for c in "rgb"))
            cos_outer, cos_inner = float(props.get("cos_outer")), float(props.get("cos_inner"))
            self.cos_outer = cos_outer
            self.scale = 1.0 / max(0.001, cos_inner - cos_outer)
            self.offset = -cos_outer * self.scale

        def _attenuation(self, cos_theta):
            ramp = dr.clip(cos_theta * self.scale + self.offset, 0.0, 1.0)
            return ramp * ramp

        def _arriving(self, it):
            """(unit direction to the light, distance, intensity x attenuation / distance^2) from ``it``."""
            d = mi.Point3f(self.position) - it.p
            dist = dr.norm(d)
            d = d / dist
            cos_theta = dr.dot(-d, mi.Vector3f(self.axis))
            return d, dist, self.intensity * (self._attenuation(cos_theta) / (dist * dist))

        def sample_direction(self, it, sample, active=True):
            d, dist, value = self._arriving(it)
            ds = dr.zeros(mi.DirectionSample3f)
            ds.p = mi.Point3f(self.position)
            ds.d, ds.dist = d, dist
            ds.pdf = mi.Float(1.0)
            ds.delta = mi.Bool(True)
            ds.time = it.time
            return ds, dr.select(active, value, mi.Color3f(0.0))

        def pdf_direction(self, it, ds, active=True):
            return mi.Float(0.0)

        def eval_direction(self, it, ds, active=True):
            return dr.select(active, self._arriving(it)[2], mi.Color3f(0.0))

        def eval(self, si, active=True):
            return mi.Color3f(0.0)

        def sample_ray(self, time, sample1, sample2, sample3, active=True):
            local = mi.warp.square_to_uniform_cone(sample2, self.cos_outer)
            pdf = mi.warp.square_to_uniform_cone_pdf(local, self.cos_outer)
            d = mi.Frame3f(mi.Vector3f(self.axis)).to_world(local)
            weight = self.intensity * (self._attenuation(local.z) / pdf)
            return mi.Ray3f(mi.Point3f(self.position), d, time), weight

        def sample_position(self, time, sample, active=True):
            ps = dr.zeros(mi.PositionSample3f)
            ps.p, ps.n, ps.time, ps.pdf, ps.delta = mi.Point3f(self.position), mi.Normal3f(self.axis), time, 1.0, True
            return ps, mi.Float(1.0)

        def sample_wavelengths(self, si, sample, active=True):
            return dr.zeros(mi.Color0f), self.intensity

        def bbox(self):
            return mi.ScalarBoundingBox3f(self.position)

        def traverse(self, callback):
            pass

        def to_string(self):
            return f"GltfSpot[position={self.position}, axis={self.axis}]"

    mi.register_emitter(PLUGIN, lambda props: GltfSpot(props))
    _registered.add(mi.variant())


def emitter_dict(position, axis, intensity, inner_cone: float, outer_cone: float) -> dict:
    """The plugin's scene-dictionary entry (call :func:`register` before ``mi.load_dict``); cone
    angles in radians, as glTF gives them."""
    if not (0.0 <= inner_cone < outer_cone <= math.pi / 2):
        raise ValueError(f"cone angles {inner_cone} / {outer_cone}")
    return {
        "type": PLUGIN,
        "cos_outer": math.cos(outer_cone),
        "cos_inner": math.cos(inner_cone),
        **{f"position_{c}": float(v) for c, v in zip("xyz", position, strict=True)},
        **{f"axis_{c}": float(v) for c, v in zip("xyz", axis, strict=True)},
        **{f"intensity_{c}": float(v) for c, v in zip("rgb", intensity, strict=True)},
    }
