//! The simulator's ground truth: the robot's true pose in the world, shared by the base that
//! moves it and the cameras that render from it.

use crate::geometry::Pose2;
use std::sync::{Arc, Mutex};

/// A shared handle on the true pose (map frame). Cloning shares it.
#[derive(Debug, Clone, Default)]
pub struct GroundTruth(Arc<Mutex<Pose2>>);

impl GroundTruth {
    pub fn new(start: Pose2) -> Self {
        GroundTruth(Arc::new(Mutex::new(start)))
    }

    /// The true pose now.
    pub fn get(&self) -> Pose2 {
        // A poisoned lock still holds the last pose written; the pose is plain data.
        *self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn set(&self, pose: Pose2) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = pose;
    }
}
