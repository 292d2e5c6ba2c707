//! The simulated robot: a 2.5-D world, the rendered cameras and the base. It replaces the
//! devices and nothing else: the same loop runs on it and on the robot.

pub mod base;
pub mod controller;
pub mod truth;
