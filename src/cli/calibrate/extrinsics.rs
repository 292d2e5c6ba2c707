//! `dsloc calibrate extrinsics`: a camera's mount on the robot from images of a chessboard at a
//! measured pose; the logic is in `crate::calibrate::extrinsics`.

use super::{parse_board, prepare_fragment, write_fragment, CharucoArgs};
use crate::calibrate::{
    calibrate_extrinsics_dir, extrinsics_fragment, parse_board_pose, ExtrinsicsCamera,
    ExtrinsicsParams, ExtrinsicsReport,
};
use crate::config::Config;
use std::path::PathBuf;

/// The camera whose mount to calibrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(in crate::cli) enum MountCamera {
    /// The left stereo camera, images in DIR/left/ (the right one follows from R and T).
    Left,
    /// The laser camera, images in DIR/off/ (laser off).
    Laser,
}

/// `dsloc calibrate extrinsics`.
#[derive(Debug, clap::Args)]
pub(in crate::cli) struct ExtrinsicsArgs {
    /// The image directory, in the layout `dsloc capture --calibration` writes: left/ for the
    /// left camera, off/ for the laser camera.
    #[arg(long)]
    images: PathBuf,
    /// Inner corners of the board, COLSxROWS, one odd and one even for a chessboard (e.g. 9x6).
    #[arg(long)]
    board: String,
    /// Side of a square, mm.
    #[arg(long)]
    square: f64,
    /// The board's measured pose in the robot frame: z,y,up (mm, centre of the inner-corner
    /// grid) and yaw,pitch,roll (degrees), as a world file's [[boards]].
    #[arg(long, allow_hyphen_values = true)]
    board_pose: String,
    /// The camera.
    #[arg(long, value_enum, default_value = "left")]
    camera: MountCamera,
    /// Configuration with the camera's intrinsics (default: the simulated robot's).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The configuration fragment to write (TOML); printed when left out.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Fewest usable images.
    #[arg(long, default_value_t = 3)]
    min_views: usize,
    #[command(flatten)]
    charuco: CharucoArgs,
}

pub(in crate::cli) fn extrinsics(args: &ExtrinsicsArgs) -> anyhow::Result<()> {
    prepare_fragment(args.out.as_deref())?;
    let (cols, rows) = parse_board(&args.board)?;
    let pose = parse_board_pose(&args.board_pose)?;
    let calibration = match &args.config {
        Some(path) => Config::load(path)?.calibration,
        None => Config::default().calibration,
    };
    let (camera, intrinsics) = match args.camera {
        MountCamera::Left => (ExtrinsicsCamera::Left, calibration.stereo.left),
        MountCamera::Laser => (ExtrinsicsCamera::Laser, calibration.laser.intrinsics),
    };
    let mut params = ExtrinsicsParams::new(cols, rows, args.square, pose, intrinsics);
    params.min_views = args.min_views;
    params.pattern = args.charuco.pattern()?;
    let report = calibrate_extrinsics_dir(&args.images, camera, &params)?;
    print_report(&report);
    let text = extrinsics_fragment(&report, camera, &args.images.display().to_string())?;
    write_fragment(args.out.as_deref(), &text)
}

fn print_report(r: &ExtrinsicsReport) {
    println!("{:<24} {:>8} {:>10} {:>10}", "image", "RMS px", "off mm", "off deg");
    for v in &r.views {
        println!("{:<24} {:>8.3} {:>10.3} {:>10.4}", v.name, v.rms_px, v.offset_mm, v.offset_deg);
    }
    for v in &r.rejected {
        println!("{:<24} rejected: {}", v.name, v.reason);
    }
    let m = &r.mount;
    let [f, l, u] = m.position_mm;
    println!(
        "mount: position [{f:.2}, {l:.2}, {u:.2}] mm, yaw {:.3}°, pitch {:.3}°, roll {:.3}°; \
         spread {:.3} mm, {:.4}° RMS",
        m.yaw_deg, m.pitch_deg, m.roll_deg, r.spread_mm, r.spread_deg
    );
}
