//! The pictures of good and bad calibration views in `docs/calibration.md`.
//!
//! ```sh
//! cargo run --release --example calibration_pictures -- CONFIG WORLD OUT.png
//! ```
//!
//! Renders the stereo pair of CONFIG's `[calibration.stereo]` (through the unrectified,
//! distorted renderer when it says `rectified = false`, as `dsloc calibrate sim-views` does)
//! from the robot standing at the origin of WORLD, a world file with one `[[boards]]` entry
//! (docs/world-format.md). It looks for that board in both images with the detector
//! `dsloc calibrate stereo` uses (`dsloc::calibrate::detect`; a board with `marker_mm` is a
//! ChArUco board), draws the corners it finds with OpenCV's `drawChessboardCorners` (ChArUco:
//! `drawDetectedCornersCharuco`), says in each image whether the board was
//! found, and writes the two images side by side at half size to OUT.png.
//! The worlds of the pictures are in `docs/img/src/`; e.g.
//!
//! ```sh
//! cargo run --release --example calibration_pictures -- \
//!     docs/img/src/distorted-rig.toml docs/img/src/good.toml docs/img/calibration-good.png
//! ```

use anyhow::{bail, Context};
use dsloc::calibrate::{detect, Dictionary, Pattern, Target};
use dsloc::config::Config;
use dsloc_hal::sim::stereo::render_stereo;
use dsloc_hal::sim::unrectified::render_unrectified_stereo;
use dsloc_hal::sim::world::World;
use dsloc_hal::{GrayImage, Pose2};
use opencv::core::{Mat, Point, Scalar, Size, Vector};
use std::path::PathBuf;

/// One camera's image in colour, with the board's corners drawn and a caption.
fn annotate(image: &GrayImage, side: &str, target: &Target) -> anyhow::Result<Mat> {
    let gray = Mat::new_rows_cols_with_data(
        image.height() as i32,
        image.width() as i32,
        image.as_slice(),
    )?;
    let mut colour = Mat::default();
    opencv::imgproc::cvt_color_def(&gray, &mut colour, opencv::imgproc::COLOR_GRAY2BGR)?;
    let corners = detect(image, target)?;
    let (cols, rows) = (target.cols, target.rows);
    let caption = match (&corners, target.pattern) {
        (Some(c), Pattern::Chessboard) => {
            opencv::calib3d::draw_chessboard_corners(
                &mut colour,
                Size::new(cols as i32, rows as i32),
                &c.points,
                true,
            )?;
            format!("{side}: {cols}x{rows} board found")
        }
        (Some(c), Pattern::Charuco { .. }) => {
            // Without the ids: at half size they would hide the board.
            let (no_ids, green) = (Vector::<i32>::new(), Scalar::new(40.0, 200.0, 40.0, 0.0));
            opencv::aruco::draw_detected_corners_charuco(&mut colour, &c.points, &no_ids, green)?;
            format!("{side}: {} of {} ChArUco corners", c.ids.len(), cols * rows)
        }
        (None, _) => format!("{side}: no {cols}x{rows} board found"),
    };
    println!("{caption}");
    let colour_of_caption = if corners.is_some() {
        Scalar::new(40.0, 200.0, 40.0, 0.0)
    } else {
        Scalar::new(40.0, 40.0, 230.0, 0.0)
    };
    opencv::imgproc::put_text(
        &mut colour,
        &caption,
        Point::new(12, 34),
        opencv::imgproc::FONT_HERSHEY_SIMPLEX,
        0.9,
        colour_of_caption,
        2,
        opencv::imgproc::LINE_AA,
        false,
    )?;
    Ok(colour)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [config, world, out] = args.as_slice() else {
        bail!("usage: calibration_pictures CONFIG WORLD OUT.png");
    };
    let config = Config::load(&PathBuf::from(config))?;
    let world = World::load(&PathBuf::from(world))?;
    let Some(board) = world.boards.first() else {
        bail!("the world has no [[boards]] entry");
    };
    let spec = &board.spec;
    let pattern = match spec.marker_mm {
        Some(marker_mm) => Pattern::Charuco { marker_mm, dictionary: Dictionary::DICT_4X4_50 },
        None => Pattern::Chessboard,
    };
    let target = Target { cols: spec.cols, rows: spec.rows, square_mm: spec.square_mm, pattern };
    let calib = &config.calibration.stereo;
    let robot = Pose2::new(0.0, 0.0, 0.0);
    let (left, right) = if calib.rectified {
        render_stereo(&world, calib, &config.sim.stereo, &robot, 0)
    } else {
        render_unrectified_stereo(&world, calib, &config.sim.stereo, &robot, 0)
    }
    .map_err(anyhow::Error::msg)?;

    let mut halves = Vector::<Mat>::new();
    for (image, side) in [(&left, "left"), (&right, "right")] {
        let full = annotate(image, side, &target)?;
        let mut half = Mat::default();
        opencv::imgproc::resize(
            &full,
            &mut half,
            Size::new(0, 0),
            0.5,
            0.5,
            opencv::imgproc::INTER_AREA,
        )?;
        halves.push(half);
    }
    let mut both = Mat::default();
    opencv::core::hconcat(&halves, &mut both)?;
    let params = Vector::<i32>::from_slice(&[opencv::imgcodecs::IMWRITE_PNG_COMPRESSION, 9]);
    if !opencv::imgcodecs::imwrite(out, &both, &params)? {
        bail!("{out}: OpenCV could not write the picture");
    }
    let size = std::fs::metadata(out).with_context(|| out.clone())?.len();
    println!("wrote {out} ({} bytes)", size);
    Ok(())
}
