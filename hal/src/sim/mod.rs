//! The simulated robot: a 2.5-D world, the rendered cameras and the base. It replaces the
//! devices and nothing else: the same loop runs on it and on the robot.

pub mod aruco;
pub mod base;
pub mod board;
pub mod collision;
pub mod controller;
mod geometry;
pub mod laser;
pub mod laser_params;
mod level;
pub mod mismatch;
pub mod raycast;
mod render;
pub mod rig;
pub mod sensor;
pub mod stereo;
mod texcache;
pub mod texture;
mod tilt;
pub mod topview;
pub mod truth;
pub mod unrectified;
pub mod vibration;
pub mod world;
mod world_check;
mod world_file;
mod world_motion;

pub use rig::default_rig;
