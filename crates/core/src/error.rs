//! User-facing errors: one line naming the file and the element at fault.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The file the problem is in (or the setting's name for option errors).
    pub file: String,
    /// The element inside it, e.g. `accessors[3]` or `animations[0].channels[1]`.
    pub element: String,
    pub message: String,
}

impl SceneError {
    pub fn new(file: impl Into<String>, element: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError { file: file.into(), element: element.into(), message: message.into() }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.element.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: {}: {}", self.file, self.element, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

pub type SceneResult<T> = Result<T, SceneError>;
