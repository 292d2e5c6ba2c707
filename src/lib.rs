//! dsloc: onboard localization for a step-wise mobile robot (Lee, Song, Cho, KAIST).
//!
//! The robot translates along Z or rotates, stops, and localizes: trimmed ICP on the laser
//! profiles and SIFT on the stereo pair, fused with Dempster–Shafer evidence combination.
//! This library holds the daemon; `hal` (crate `dsloc-hal`) holds the devices.

pub mod calibrate;
pub mod calibrate_errors;
pub mod cli;
pub mod config;
pub mod daemon;
pub mod dataset;
pub mod devices;
pub mod eval;
pub mod experiment;
pub mod fusion;
pub mod heap;
pub mod ipc;
pub mod laser;
pub mod localize;
pub mod map;
pub mod moves;
pub mod notify;
pub mod output;
pub mod planner;
pub mod record;
pub mod safety;
pub mod stats;
pub mod vision;
