//! glTF 2.0 import (.gltf and .glb) into a [`SceneDesc`].

use super::SceneDesc;
use crate::error::{SceneError, SceneResult};

/// Reads a glTF file. Every problem with the file is a [`SceneError`] naming the element.
pub fn load_gltf(path: &str) -> SceneResult<SceneDesc> {
    Err(SceneError::new(path, "", "glTF import is not built yet"))
}
