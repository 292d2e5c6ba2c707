//! Placeholder: being written.

use serde::{Deserialize, Serialize};

/// Parameters (to be written).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TriangulationParams {}
