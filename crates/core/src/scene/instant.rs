//! A scene frozen at one instant. When every sample of a frame is taken at the same time (a
//! shutter of 0), nothing in the scene needs to move during the frame: the scene as it is then
//! renders the same image faster. Its moving instances are flattened with the static ones into
//! the world-space BVH, its keyed materials and lights become plain ones (the vector lanes and
//! the static light paths take them), and its camera stops evaluating its motion per ray.
//!
//! The frozen scene keeps every instance and material at its index, so a path's addresses
//! mean the same in both; meshes, textures and environment maps are shared.

use std::sync::{Arc, Mutex};

use super::build::{build_lights, Parts};
use super::{PunctualKind, PunctualLightDesc, Scene};
use crate::animation::Motion;

/// Above this many triangles over all instances a frozen scene is not built: flattening them
/// again for every frame could cost more than a frame gains (0.32 s for 2¹⁸ triangles, 1.7 s
/// for 2²⁰ on a 2-core AMD EPYC). The choice depends on the scene alone, never on the samples
/// of a call, so that how a frame is split into passes does not change its image.
const FREEZE_TRIANGLES: usize = 1 << 18;

/// The last frozen instant of a scene, so that the passes of one frame build it once.
#[derive(Default)]
pub(super) struct Memo(Mutex<Option<(u64, Arc<Scene>)>>);

impl Scene {
    /// Whether anything in the scene changes over time.
    pub fn is_animated(&self) -> bool {
        self.accel.instances.iter().any(|i| i.deformation.is_some()) || self.changes_rigidly()
    }

    /// Whether something that freezing fixes changes over time: an instance's placement or
    /// visibility, the camera, a material, a punctual light.
    fn changes_rigidly(&self) -> bool {
        self.accel.instances.iter().any(|i| i.motion.is_animated() || i.visibility.is_some())
            || self.camera.motion.is_animated()
            || self.camera.lens_keys.is_some()
            || self.materials.iter().any(|m| m.is_animated())
            || self.punctual_lights.iter().any(|l| l.motion.is_animated() || l.keys.is_some())
    }

    /// The scene frozen at `time`, or `None` when it would not be faster (nothing in it
    /// changes except deforming meshes, or it is too large to flatten again per frame). The
    /// last one asked for is kept.
    pub fn instant(&self, time: f64) -> Option<Arc<Scene>> {
        let mut memo = self.instant.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((bits, scene)) = memo.as_ref() {
            if *bits == time.to_bits() {
                return Some(scene.clone());
            }
        }
        let frozen = Arc::new(self.frozen_at(time)?);
        *memo = Some((time.to_bits(), frozen.clone()));
        Some(frozen)
    }

    /// The scene as it is at `time` (see `instant`, which keeps the last one).
    pub fn frozen_at(&self, time: f64) -> Option<Scene> {
        if !self.changes_rigidly() || self.accel.instanced_triangles() > FREEZE_TRIANGLES {
            return None;
        }
        let accel = self.accel.frozen_at(time).unwrap_or_else(|| self.accel.clone());
        let materials: Vec<_> = self.materials.iter().map(|m| m.frozen_at(time)).collect();
        let punctual_lights: Vec<_> = self.punctual_lights.iter().map(|l| frozen_light(l, time)).collect();
        let (lights, _) = build_lights(&accel, &materials, &punctual_lights, self.environment.as_ref());
        let parts = Parts {
            source: self.source.clone(),
            accel,
            materials,
            textures: self.textures.clone(),
            camera: self.camera.frozen_at(time),
            camera_name: self.camera_name.clone(),
            punctual_lights,
            environment: self.environment.clone(),
            duration: self.duration,
        };
        Some(Scene::from_parts(parts, lights, self.info.clone(), Vec::new()))
    }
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
