//! The laser path (paper, section 3): laser frame → stripe → 2-D profile in the robot frame →
//! segments and corners → trimmed ICP against the previous profile → estimate and U_icp.
//!
//! Pure functions over plain parameter structs; no I/O.

pub mod profile;
mod step;
pub mod stripe;
pub mod triangulate;
pub mod tricp;
pub mod uncertainty;

pub use step::{
    laser_step, laser_step_on_share, profile_window, window_len, LaserEvidence, LaserFailure,
};

use serde::{Deserialize, Serialize};

/// One point of a laser profile, in the robot frame at capture time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    /// Forward, mm.
    pub z_mm: f64,
    /// Left, mm.
    pub y_mm: f64,
    /// Image column the point came from.
    pub column: u32,
    /// Sub-pixel image row of the stripe centre.
    pub row: f64,
    /// How trustworthy the stripe was in that column: peak height over the noise level
    /// (a signal-to-noise ratio, ≥ the extraction threshold).
    pub quality: f64,
}

/// A straight piece of the profile: indices into the profile's points, inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub first: usize,
    pub last: usize,
    /// Root-mean-square distance of the segment's points from its fitted line, mm.
    pub rms_mm: f64,
}

/// Where two segments meet at an angle: a corner of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    pub z_mm: f64,
    pub y_mm: f64,
    /// Turn between the two segments, radians (0 = straight on).
    pub angle_rad: f64,
}

/// A laser profile: ordered points (by bearing, right to left), its segments and corners.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Profile {
    pub points: Vec<ProfilePoint>,
    pub segments: Vec<Segment>,
    pub corners: Vec<Corner>,
}

/// Parameters of the laser path (`[laser]` in the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LaserParams {
    pub stripe: stripe::StripeParams,
    pub triangulation: triangulate::TriangulationParams,
    pub profile: profile::ProfileParams,
    pub tricp: tricp::TricpParams,
    pub uncertainty: uncertainty::UncertaintyTable,
}
