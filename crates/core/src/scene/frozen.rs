//! A scene frozen over a frame's shutter. What does not change while the shutter is open need
//! not move during the frame: the scene with it fixed renders the same image faster. With a
//! shutter of 0 (an instant, the default) that is everything but deforming meshes; with an
//! open one, the objects, lights, materials and camera that rest during it. Resting instances
//! are flattened into world space (with the static ones, or beside them when those are many),
//! keyed materials and lights become plain ones (the vector lanes and the static light paths
//! take them), a camera at rest stops evaluating its motion per ray, and the instances that
//! move are bounded by their sweep over the shutter alone.
//!
//! The frozen scene keeps every instance and material at its index, so a path's addresses
//! mean the same in both; meshes, textures and environment maps are shared.

use std::sync::{Arc, Mutex};

use super::build::{build_lights, Parts};
use super::{PunctualKind, PunctualLightDesc, Scene};
use crate::animation::Motion;

/// At most this many triangles are flattened again for a frozen shutter (the instances fixed
/// then, and the static ones with them when there are few of those: `Accel::frozen_over`):
/// flattening costs 0.32 s for 2¹⁸ triangles and 1.7 s for 2²⁰ on a 2-core AMD EPYC, which
/// could be more than a frame gains. The choice depends on the scene and the shutter alone,
/// never on the samples of a call, so that how a frame is split into passes does not change
/// its image.
const FREEZE_TRIANGLES: usize = 1 << 18;

/// The last frozen shutter of a scene, so that the passes of one frame build it once.
#[derive(Default)]
pub(super) struct Memo(Mutex<Option<Kept>>);

struct Kept {
    /// The shutter's ends, bit for bit.
    shutter: (u64, u64),
    scene: Arc<Scene>,
}

impl Scene {
    /// Whether anything in the scene changes over time.
    pub fn is_animated(&self) -> bool {
        self.accel.instances.iter().any(|i| i.deformation.is_some() || i.motion.is_animated() || i.visibility.as_ref().is_some_and(|v| v.fixed().is_none()))
            || self.camera.is_animated()
            || self.materials.iter().any(|m| m.is_animated())
            || self.punctual_lights.iter().any(|l| l.motion.is_animated() || l.keys.is_some())
    }

    /// Whether the camera, a material or a punctual light is animated but does not change
    /// during [a, b].
    fn others_rest_during(&self, a: f64, b: f64) -> bool {
        let light_rests = |l: &PunctualLightDesc| (l.motion.is_animated() || l.keys.is_some()) && light_constant_over(l, a, b);
        (self.camera.is_animated() && self.camera.constant_over(a, b))
            || self.materials.iter().any(|m| m.is_animated() && m.constant_over(a, b))
            || self.punctual_lights.iter().any(light_rests)
    }

    /// The scene frozen over the shutter [a, b] (a = b for an instant), or `None` when it would
    /// not be faster: nothing in it that changes rests during [a, b] (deforming meshes are
    /// never frozen) and at most two instances move then, or what rests is too large to
    /// flatten again per frame. The last one asked for is kept.
    pub fn frozen(&self, a: f64, b: f64) -> Option<Arc<Scene>> {
        let shutter = (a.to_bits(), b.to_bits());
        let mut memo = self.frozen.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(kept) = memo.as_ref().filter(|kept| kept.shutter == shutter) {
            return Some(kept.scene.clone());
        }
        let scene = Arc::new(self.frozen_over(a, b)?);
        *memo = Some(Kept { shutter, scene: scene.clone() });
        Some(scene)
    }

    /// The scene as it is over [a, b]: what does not change then fixed at its value then, the
    /// rest as it is (see `frozen`, which keeps the last one).
    pub fn frozen_over(&self, a: f64, b: f64) -> Option<Scene> {
        let accel = self.accel.frozen_over(a, b, FREEZE_TRIANGLES);
        if accel.is_none() && !self.others_rest_during(a, b) {
            return None;
        }
        let accel = accel.map_or_else(|| self.accel.clone(), Arc::new);
        let materials: Vec<_> = self.materials.iter().map(|m| if m.constant_over(a, b) { m.frozen_at(a) } else { m.clone() }).collect();
        let punctual_lights: Vec<_> = self.punctual_lights.iter().map(|l| if light_constant_over(l, a, b) { frozen_light(l, a) } else { l.clone() }).collect();
        let (lights, _) = build_lights(&accel, &materials, &punctual_lights, self.environment.as_ref(), Some(&self.lights));
        let camera = if self.camera.constant_over(a, b) { self.camera.frozen_at(a) } else { self.camera.clone() };
        let parts = Parts {
            source: self.source.clone(),
            accel,
            materials,
            textures: self.textures.clone(),
            camera,
            camera_name: self.camera_name.clone(),
            punctual_lights,
            environment: self.environment.clone(),
            duration: self.duration,
        };
        Some(Scene::from_parts(parts, lights, self.info.clone(), Vec::new()))
    }
}

/// Whether a punctual light is placed and shines the same at every time in [a, b].
fn light_constant_over(l: &PunctualLightDesc, a: f64, b: f64) -> bool {
    l.motion.constant_over(a, b) && l.keys.as_ref().is_none_or(|k| k.constant_over(a, b))
}

/// A punctual light as it is at `time`: placed, with its colour × intensity and cone then.
fn frozen_light(l: &PunctualLightDesc, time: f64) -> PunctualLightDesc {
    let Some(keys) = &l.keys else { return PunctualLightDesc { motion: Motion::fixed(l.motion.at(time)), ..l.clone() } };
    let kind = match &l.kind {
        PunctualKind::Spot { .. } => {
            let (inner_cone, outer_cone) = keys.cone_angles_at(time);
            PunctualKind::Spot { inner_cone, outer_cone }
        }
        other => other.clone(),
    };
    PunctualLightDesc { name: l.name.clone(), kind, intensity: keys.intensity.at(time), motion: Motion::fixed(l.motion.at(time)), keys: None }
}
