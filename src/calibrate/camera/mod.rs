//! `calibrate camera`: one camera's intrinsics and distortion from chessboard or ChArUco views
//! in one folder, the laser camera's above all (the stereo pair has `calibrate stereo`). The
//! same rules as the stereo calibration: views without the board or with too few corners are
//! rejected, one round of outlier rejection on the per-view errors.

mod error;
mod fragment;

pub use error::CameraCalibError;
pub use fragment::{camera_fragment, CalibratedCamera};

use super::core::folder::first_image;
use super::core::outliers::{kept, solve_without_outliers, OutlierRule};
use super::core::solve::{fit_camera, intrinsics, CameraFit};
use super::core::{detect, read_folder, RejectedView, Target};
use dsloc_hal::{GrayImage, Intrinsics};
use opencv::core::{Point2f, Point3f, Size, Vector};
use std::path::{Path, PathBuf};

/// The folder's layout, for messages.
const LAYOUT: &str = "one folder of PNG images of one camera";

/// The board and the rules of a camera calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraCalibParams {
    /// The board.
    pub target: Target,
    /// Fewest usable views.
    pub min_views: usize,
    /// A view whose RMS error exceeds this many times the median is an outlier...
    pub outlier_factor: f64,
    /// ... unless its error is below this many pixels.
    pub outlier_floor_px: f64,
}

impl CameraCalibParams {
    /// At least 6 views, outliers above 3 × the median error and 0.5 px.
    pub fn new(target: Target) -> Self {
        CameraCalibParams { target, min_views: 6, outlier_factor: 3.0, outlier_floor_px: 0.5 }
    }

    fn check(&self) -> Result<(), CameraCalibError> {
        let bad = |key: &str, reason: String| {
            Err(CameraCalibError::InvalidParams { key: key.into(), reason })
        };
        let t = &self.target;
        if let Some((key, reason)) = t.charuco_problem() {
            return bad(key, reason);
        }
        if t.cols < 2 || t.rows < 2 {
            return bad(
                "board",
                format!("{}x{}: at least 2 inner corners each way", t.cols, t.rows),
            );
        }
        if !(t.square_mm.is_finite() && t.square_mm > 0.0) {
            return bad("square", format!("{} mm must be a positive length", t.square_mm));
        }
        if self.min_views < 3 {
            return bad("min_views", format!("{} is below 3", self.min_views));
        }
        Ok(())
    }
}

/// One used view's error.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraViewError {
    /// The image's file name.
    pub name: String,
    /// Corners found.
    pub corners: usize,
    /// RMS reprojection error, px.
    pub rms_px: f64,
}

/// The result of a camera calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraCalibReport {
    /// The intrinsics and distortion (k3 kept at 0).
    pub intrinsics: Intrinsics,
    /// The views used, with their errors.
    pub views: Vec<CameraViewError>,
    /// The views left out, and why.
    pub rejected: Vec<RejectedView>,
    /// RMS reprojection error over the used views, px.
    pub rms_px: f64,
    /// Standard deviations of fx, fy, cx, cy as OpenCV estimates them, px.
    pub sigma_px: [f64; 4],
}

/// Calibrate the camera whose images are in `dir` (one folder of images of one size).
pub fn calibrate_camera_dir(
    dir: &Path,
    params: &CameraCalibParams,
) -> Result<CameraCalibReport, CameraCalibError> {
    params.check()?;
    let images = read_folder(dir, LAYOUT)?;
    calibrate_camera(&images, params, dir)
}

/// Calibrate on `images` (name, path, image) of the folder `dir`, all of one size.
pub fn calibrate_camera(
    images: &[(String, PathBuf, GrayImage)],
    params: &CameraCalibParams,
    dir: &Path,
) -> Result<CameraCalibReport, CameraCalibError> {
    params.check()?;
    let target = &params.target;
    let (_, _, first) = first_image(images, dir, LAYOUT)?;
    let size = Size::new(first.width() as i32, first.height() as i32);
    let (mut found, mut rejected) = (Vec::new(), Vec::new());
    for (name, path, image) in images {
        match detect(image, target)? {
            Some(d) => found.push((name.clone(), d.object_points(target), d.points)),
            None => rejected.push(RejectedView {
                name: name.clone(),
                reason: format!("no board found in {}", path.display()),
            }),
        }
    }
    if found.is_empty() {
        return Err(CameraCalibError::NoBoardFound {
            dir: dir.to_path_buf(),
            board: target.describe(),
            images: images.len(),
        });
    }
    let too_few = |usable: usize, rejected: usize| CameraCalibError::TooFewViews {
        dir: dir.to_path_buf(),
        usable,
        min: params.min_views,
        rejected,
    };
    let rule = OutlierRule {
        factor: params.outlier_factor,
        floor: params.outlier_floor_px,
        min_views: params.min_views,
    };
    let names: Vec<&str> = found.iter().map(|(name, ..)| name.as_str()).collect();
    let (solution, keep) = solve_without_outliers(
        &names,
        &rule,
        |keep| solve_kept(&found, keep, size),
        |s| s.per_view_px.clone(),
        too_few,
        &mut rejected,
    )?;
    let views = kept(&found, &keep)
        .zip(&solution.per_view_px)
        .map(|((name, _, points), &rms_px)| CameraViewError {
            name: name.clone(),
            corners: points.len(),
            rms_px,
        })
        .collect();
    Ok(CameraCalibReport {
        intrinsics: intrinsics(&solution.k, &solution.d, size)?,
        views,
        rejected,
        rms_px: solution.rms_px,
        sigma_px: solution.sigma_px,
    })
}

type Found = (String, Vector<Point3f>, Vector<Point2f>);

fn solve_kept(found: &[Found], keep: &[bool], size: Size) -> Result<CameraFit, CameraCalibError> {
    let (mut object, mut image) = (Vector::new(), Vector::new());
    for (_, o, i) in kept(found, keep) {
        object.push(o.clone());
        image.push(i.clone());
    }
    Ok(fit_camera(&object, &image, size)?)
}
