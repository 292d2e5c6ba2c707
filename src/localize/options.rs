//! How a [`super::Localizer`] runs: which sensors, and what each step is matched against.

/// The sensors a localizer uses; a sensor left out is not run, and gives no evidence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sensors {
    /// TrICP and SIFT, fused (the robot).
    #[default]
    Both,
    /// TrICP alone ("TrICP only" of the experiments).
    LaserOnly,
    /// SIFT alone ("SIFT only").
    VisionOnly,
}

impl Sensors {
    pub fn laser(self) -> bool {
        self != Sensors::VisionOnly
    }

    pub fn vision(self) -> bool {
        self != Sensors::LaserOnly
    }
}

/// What each step's frames are matched against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reference {
    /// The views of the last accepted step (the robot): a refused step leaves the pose, the
    /// models and the maps where they were, and the next step matches across both moves.
    #[default]
    LastAccepted,
    /// The previous step's views whatever it gave (the paper's frame-to-frame reference, as
    /// the experiments judge each move alone, and for a route fixed in advance): a refused
    /// step moves the pose on by the odometry and its views become the next step's models (a
    /// re-anchoring on dead reckoning); the maps take trusted steps only.
    PreviousFrame,
}

/// How a localizer runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalizeOptions {
    pub sensors: Sensors,
    pub reference: Reference,
    /// TrICP matches only the middle share (0, 1] of each current profile (the overlap
    /// experiment); the model is the whole previous profile.
    pub profile_share: f64,
}

impl Default for LocalizeOptions {
    /// The robot's: both sensors, against the last accepted step, whole profiles.
    fn default() -> Self {
        LocalizeOptions {
            sensors: Sensors::Both,
            reference: Reference::LastAccepted,
            profile_share: 1.0,
        }
    }
}
