//! TEMPORARY
use super::Scene;
use crate::Result;
use std::path::Path;
pub fn load(path: &Path) -> Result<Scene> { Err(crate::Error::scene(path, "", "scene loading not merged yet")) }
pub fn parse(_text: &str, file: &Path) -> Result<Scene> { load(file) }
