//! Calibration tools (issue 8): `dsloc calibrate stereo`, the stereo pair from chessboard
//! images, and `dsloc calibrate laser`, the range finder's laser plane from images of the laser
//! line on a chessboard, and `dsloc calibrate extrinsics`, a camera's mount on the robot from
//! a chessboard at a measured pose, as pure functions over plain parameter structs (the CLI in
//! `cli/calibrate.rs`).
//!
//! Image layouts: `DIR/left/NAME.png` and `DIR/right/NAME.png`, one view pair per file name,
//! in name order ([`layout`]); for the laser, `DIR/off/NAME.png` (laser off) and
//! `DIR/on/NAME.png` (laser on) ([`laser_layout`]). [`simulate`] and [`laser_simulate`] render
//! such images from the simulator.

pub mod camera;
pub mod camera_error;
pub mod camera_fragment;
pub mod capture;
pub mod capture_sim;
pub mod charuco;
pub mod corners;
pub mod error;
pub mod extrinsics;
pub mod extrinsics_error;
pub mod extrinsics_fragment;
mod extrinsics_mean;
pub mod extrinsics_pose;
pub mod folder;
pub mod fragment;
pub mod laser;
pub mod laser_error;
mod laser_fit;
pub mod laser_fragment;
pub mod laser_layout;
pub mod laser_simulate;
mod laser_view;
pub mod layout;
mod outliers;
pub mod simulate;
mod solve;
pub mod stereo;
pub mod target;

pub use camera::{
    calibrate_camera, calibrate_camera_dir, CameraCalibParams, CameraCalibReport, CameraViewError,
};
pub use camera_error::CameraCalibError;
pub use camera_fragment::{camera_fragment, CalibratedCamera};
pub use capture::{capture_view, prepare_capture_dir, CaptureError, CAPTURE_FOLDERS};
pub use capture_sim::{board_for_view, board_view_cameras};
pub use charuco::Dictionary;
pub use error::StereoCalibError;
pub use extrinsics::{
    calibrate_extrinsics, calibrate_extrinsics_dir, read_camera_images, ExtrinsicsCamera,
    ExtrinsicsParams, ExtrinsicsReport, ExtrinsicsView, RejectedImage,
};
pub use extrinsics_error::ExtrinsicsError;
pub use extrinsics_fragment::extrinsics_fragment;
pub use extrinsics_pose::{mount_from_isometry, parse_board_pose, robot_from_board};
pub use fragment::fragment;
pub use laser::{
    calibrate_laser, calibrate_laser_dir, LaserCalibParams, LaserCalibReport, LaserViewResidual,
};
pub use laser_error::LaserCalibError;
pub use laser_fragment::laser_fragment;
pub use laser_layout::{read_laser_views, write_laser_views, LaserView};
pub use laser_simulate::{
    calibration_exposure, default_laser_board_poses, render_laser_board_views,
};
pub use layout::{read_pairs, write_pairs, ImagePair};
pub use simulate::{default_board_poses, render_board_views, BoardPose};
pub use stereo::{
    calibrate_stereo, calibrate_stereo_dir, RejectedView, StereoCalibParams, StereoCalibReport,
    ViewError,
};
pub use target::{detect, Detection, Pattern, Target};
pub mod sequence;
pub mod sequence_error;
pub mod sequence_fragment;
pub mod sequence_params;
pub mod sequence_poses;
mod sequence_project;
mod sequence_refine;
pub mod sequence_report;
pub mod sequence_simulate;
mod sequence_solve;

pub use sequence::{calibrate_sequence, calibrate_sequence_dir, read_sequence, SequenceImage};
pub use sequence_error::SequenceError;
pub use sequence_fragment::sequence_fragment;
pub use sequence_params::SequenceParams;
pub use sequence_poses::{read_poses, write_poses, PoseLine, POSES_FILE, POSES_HEADER};
pub use sequence_report::{SequencePair, SequenceReport, SequenceView};
pub use sequence_simulate::{
    default_sequence_board, default_sequence_moves, render_sequence, sequence_poses,
    write_sequence, SequenceFrame, SequenceSimCamera, SequenceSimParams,
};
