//! Calibration tools (issue 8): `dsloc calibrate stereo`, the stereo pair from chessboard
//! images, as pure functions over plain parameter structs (the CLI in `cli/calibrate.rs`).
//!
//! Image layout: `DIR/left/NAME.png` and `DIR/right/NAME.png`, one view pair per file name,
//! in name order ([`layout`]). [`simulate`] renders such pairs from the simulator.

pub mod corners;
pub mod error;
pub mod fragment;
pub mod layout;
pub mod simulate;
mod solve;
pub mod stereo;

pub use error::StereoCalibError;
pub use fragment::fragment;
pub use layout::{read_pairs, write_pairs, ImagePair};
pub use simulate::{default_board_poses, render_board_views, BoardPose};
pub use stereo::{
    calibrate_stereo, calibrate_stereo_dir, RejectedView, StereoCalibParams, StereoCalibReport,
    ViewError,
};
