//! `dsloc calibrate camera`: one camera's intrinsics and distortion (the laser camera's, by
//! default) from board views in its folder; the logic is in `crate::calibrate::camera`.

use super::{parse_board, prepare_fragment, write_fragment, CharucoArgs};
use crate::calibrate::{
    calibrate_camera_dir, camera_fragment, CalibratedCamera, CameraCalibParams, CameraCalibReport,
    Target,
};
use std::path::PathBuf;

/// The camera to calibrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(in crate::cli) enum Camera {
    /// The laser camera, images in DIR/off/ (laser off).
    Laser,
    /// The left stereo camera, images in DIR/left/.
    Left,
    /// The right stereo camera, images in DIR/right/.
    Right,
}

/// `dsloc calibrate camera`.
#[derive(Debug, clap::Args)]
pub(in crate::cli) struct CameraArgs {
    /// The image directory, in the layout `dsloc capture --calibration` writes (off/ for the
    /// laser camera, left/ and right/ for the stereo cameras).
    #[arg(long)]
    images: PathBuf,
    /// Inner corners of the board, COLSxROWS (e.g. 9x6).
    #[arg(long)]
    board: String,
    /// Side of a square, mm.
    #[arg(long)]
    square: f64,
    /// The camera.
    #[arg(long, value_enum, default_value = "laser")]
    camera: Camera,
    /// The configuration fragment to write (TOML); printed when left out.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Fewest usable views.
    #[arg(long, default_value_t = 6)]
    min_views: usize,
    #[command(flatten)]
    charuco: CharucoArgs,
}

pub(in crate::cli) fn camera(args: &CameraArgs) -> anyhow::Result<()> {
    prepare_fragment(args.out.as_deref())?;
    let (cols, rows) = parse_board(&args.board)?;
    let target = Target { cols, rows, square_mm: args.square, pattern: args.charuco.pattern()? };
    let mut params = CameraCalibParams::new(target);
    params.min_views = args.min_views;
    let camera = match args.camera {
        Camera::Laser => CalibratedCamera::Laser,
        Camera::Left => CalibratedCamera::Left,
        Camera::Right => CalibratedCamera::Right,
    };
    let dir = args.images.join(camera.folder());
    let report = calibrate_camera_dir(&dir, &params)?;
    print_report(&report);
    let text = camera_fragment(&report, camera, &dir.display().to_string())?;
    write_fragment(args.out.as_deref(), &text)
}

fn print_report(r: &CameraCalibReport) {
    println!("{:<24} {:>8} {:>8}", "view", "corners", "RMS px");
    for v in &r.views {
        println!("{:<24} {:>8} {:>8.3}", v.name, v.corners, v.rms_px);
    }
    for v in &r.rejected {
        println!("{:<24} rejected: {}", v.name, v.reason);
    }
    let k = &r.intrinsics;
    let d: Vec<String> = k.distortion.iter().map(|d| format!("{d:.5}")).collect();
    let [sfx, sfy, scx, scy] = r.sigma_px;
    println!(
        "fx {:.2} ± {sfx:.2}  fy {:.2} ± {sfy:.2}  cx {:.2} ± {scx:.2}  cy {:.2} ± {scy:.2}  \
         distortion [{}]",
        k.fx,
        k.fy,
        k.cx,
        k.cy,
        d.join(", ")
    );
    println!("RMS {:.3} px over {} views", r.rms_px, r.views.len());
}
