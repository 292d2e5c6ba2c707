//! The ways of estimating a move that the experiments compare: each sensor alone and their
//! Dempster–Shafer fusion, each a localizer as the robot runs it ([`crate::localize`]: the
//! validation gate around the odometry, the fusion, then the safety check of `[safety]`). A
//! method whose step is refused leaves the robot on its odometry.

use crate::localize::Sensors;
use dsloc_hal::Pose2;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    Tricp,
    Sift,
    Fusion,
}

impl Method {
    pub const ALL: [Method; 3] = [Method::Tricp, Method::Sift, Method::Fusion];

    /// The name in CSV files.
    pub fn key(self) -> &'static str {
        match self {
            Method::Tricp => "tricp",
            Method::Sift => "sift",
            Method::Fusion => "fusion",
        }
    }

    /// The name in tables and plots.
    pub fn title(self) -> &'static str {
        match self {
            Method::Tricp => "TrICP only",
            Method::Sift => "SIFT only",
            Method::Fusion => "fusion",
        }
    }

    /// The localizer's sensors.
    pub fn sensors(self) -> Sensors {
        match self {
            Method::Tricp => Sensors::LaserOnly,
            Method::Sift => Sensors::VisionOnly,
            Method::Fusion => Sensors::Both,
        }
    }
}

/// A method's result for one move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodEstimate {
    /// `None`: the step was refused, the robot moves on the odometry.
    pub motion: Option<Pose2>,
    /// The sensor's U, or the fused mass left on the whole frame Θ (Tz line); 1 for none.
    pub uncertainty: f64,
}

impl MethodEstimate {
    /// The motion the robot moves on.
    pub fn used(&self, odometry: Pose2) -> Pose2 {
        self.motion.unwrap_or(odometry)
    }
}
