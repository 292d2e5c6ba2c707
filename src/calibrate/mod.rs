//! The calibration procedures, as pure functions over plain parameter structs (the commands
//! in `cli/calibrate.rs`), each in its own folder:
//!
//! - [`stereo`], `dsloc calibrate stereo`: the stereo pair (each camera's intrinsics, the
//!   pair's R and T) from board views in `DIR/left/` and `DIR/right/`;
//! - [`camera`], `dsloc calibrate camera`: one camera's intrinsics (the laser camera's above
//!   all) from board views in one folder;
//! - [`laser`], `dsloc calibrate laser`: the range finder's laser plane from views of the laser
//!   line on a chessboard, `DIR/off/` (laser off) and `DIR/on/` (laser on);
//! - [`extrinsics`], `dsloc calibrate extrinsics`: a camera's mount on the robot from a board
//!   at a measured pose;
//! - [`sequence`], `dsloc calibrate extrinsics-sequence`: a camera's mount from a board
//!   standing anywhere while the robot turns and moves, with its odometry (`DIR/poses.csv`).
//!
//! Around a shared [`core`]: the board and its detection (chessboard or ChArUco), the image
//! folders and the two-folder layout, the OpenCV calls, the one outlier rule, the one
//! configuration-fragment writer, the simulator's board poses, and [`DetectionError`], which
//! every procedure's error wraps. Each procedure also renders its views from the simulator
//! (`calibrate sim-views`, `calibrate sim-sequence`); [`capture`] saves real or simulated
//! frames in the layouts the procedures read (`dsloc capture --calibration`).

pub mod camera;
pub mod capture;
pub mod core;
pub mod extrinsics;
pub mod laser;
pub mod sequence;
pub mod stereo;

pub use self::core::{
    detect, find_corners, BoardPose, DetectionError, Dictionary, FolderError, ImagePair,
    PairLayout, Pattern, RejectedView, Target,
};
pub use camera::{
    calibrate_camera, calibrate_camera_dir, camera_fragment, CalibratedCamera, CameraCalibError,
    CameraCalibParams, CameraCalibReport, CameraViewError,
};
pub use capture::{
    board_for_view, board_view_cameras, capture_view, prepare_capture_dir, CaptureError,
    CAPTURE_FOLDERS,
};
pub use extrinsics::{
    calibrate_extrinsics, calibrate_extrinsics_dir, extrinsics_fragment, mount_from_isometry,
    parse_board_pose, read_camera_images, robot_from_board, ExtrinsicsCamera, ExtrinsicsError,
    ExtrinsicsParams, ExtrinsicsReport, ExtrinsicsView,
};
pub use laser::{
    calibrate_laser, calibrate_laser_dir, calibration_exposure, default_laser_board_poses,
    laser_fragment, render_laser_board_views, write_laser_views, LaserCalibError, LaserCalibParams,
    LaserCalibReport, LaserViewResidual, LASER_LAYOUT,
};
pub use sequence::{
    calibrate_sequence, calibrate_sequence_dir, default_sequence_board, default_sequence_moves,
    read_poses, read_sequence, render_sequence, sequence_fragment, sequence_poses, write_poses,
    write_sequence, PoseLine, SequenceError, SequenceFrame, SequenceImage, SequencePair,
    SequenceParams, SequenceReport, SequenceSimCamera, SequenceSimParams, SequenceView, POSES_FILE,
    POSES_HEADER,
};
pub use stereo::{
    calibrate_stereo, calibrate_stereo_dir, default_board_poses, render_board_views,
    stereo_fragment, write_pairs, StereoCalibError, StereoCalibParams, StereoCalibReport,
    ViewError, STEREO_LAYOUT,
};
