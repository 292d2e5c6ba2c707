//! A world file as written (docs/world-format.md): the serde types [`super::world`] reads.

use super::board::BoardSpec;
use super::texture::TextureSpec;
use serde::Deserialize;

/// A per-face texture override.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaceOverride {
    /// The edge index (face `k` runs from point `k` to point `k + 1`).
    pub edge: usize,
    /// The texture of that face.
    pub texture: TextureSpec,
}

/// One extruded polygon as written in the file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Free text, for messages.
    pub name: String,
    /// Free label (wall, box, leg, shelf, panel, ...), used for the top-view colour.
    pub kind: String,
    /// Vertices `[z, y]` in mm, map frame.
    pub polygon: Vec<[f64; 2]>,
    /// A solid polygon (true, default) or an open polyline seen from both sides.
    #[serde(default = "default_closed")]
    pub closed: bool,
    /// Height of the lower end above the floor, mm.
    #[serde(default)]
    pub bottom_mm: f64,
    /// Height of the upper end above the floor, mm.
    pub top_mm: f64,
    /// The texture of every face and of the caps.
    #[serde(default)]
    pub texture: TextureSpec,
    /// Per-face texture overrides.
    #[serde(default)]
    pub faces: Vec<FaceOverride>,
}

fn default_closed() -> bool {
    true
}

fn default_sky() -> f64 {
    18.0
}

/// A world file as written, before the check (`world_check.rs`) and the build.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WorldFile {
    pub(super) name: String,
    #[serde(default = "default_sky")]
    pub(super) sky: f64,
    #[serde(default)]
    pub(super) floor: Option<TextureSpec>,
    #[serde(default)]
    pub(super) objects: Vec<ObjectSpec>,
    #[serde(default)]
    pub(super) boards: Vec<BoardSpec>,
}
