//! `dsloc calibrate extrinsics`: where a camera sits on the robot, from images of a chessboard
//! at a measured pose in the robot frame. Per image: the board's pose in the camera by PnP on
//! the sub-pixel corners, then robot_from_camera = robot_from_board · camera_from_board⁻¹;
//! over the images (board and robot unmoved: they differ by noise only), the median position
//! and the mean rotation of the images near the medoid.

mod error;
mod fragment;
pub(crate) mod mean;
pub(crate) mod pose;

pub use error::ExtrinsicsError;
pub use fragment::extrinsics_fragment;
pub(crate) use fragment::mount_fragment;
pub use pose::{mount_from_isometry, parse_board_pose, robot_from_board};

use super::core::{read_images, BoardPose, FolderError, Pattern, RejectedView, Target};
use dsloc_hal::{GrayImage, Intrinsics, Mount};
use mean::robust_mean;
use nalgebra::Isometry3;
use pose::{board_in_image, camera_from_points};
use std::path::{Path, PathBuf};

/// The camera whose mount is calibrated, and its folder in the capture layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtrinsicsCamera {
    /// The left stereo camera: `DIR/left/` (the right one follows from the stereo extrinsics).
    Left,
    /// The laser camera: `DIR/off/` (laser off, the board's pattern unlit).
    Laser,
}

impl ExtrinsicsCamera {
    /// The camera's image folder in the capture layout.
    pub fn folder(self) -> &'static str {
        match self {
            ExtrinsicsCamera::Left => "left",
            ExtrinsicsCamera::Laser => "off",
        }
    }

    /// Where its images go, for messages.
    pub fn layout(self) -> &'static str {
        match self {
            ExtrinsicsCamera::Left => "the left camera's images in DIR/left/, as PNG",
            ExtrinsicsCamera::Laser => "the laser camera's laser-off images in DIR/off/, as PNG",
        }
    }
}

/// The board, its measured pose, the camera's intrinsics and the acceptance rules.
#[derive(Debug, Clone)]
pub struct ExtrinsicsParams {
    /// Inner corners along the board's x axis.
    pub cols: u32,
    /// Inner corners along the board's y axis.
    pub rows: u32,
    /// Side of a square, mm.
    pub square_mm: f64,
    /// Chessboard or ChArUco.
    pub pattern: Pattern,
    /// Where the board is in the robot frame (centre of the inner-corner grid).
    pub board_pose: BoardPose,
    /// The camera's intrinsics (from its calibration).
    pub intrinsics: Intrinsics,
    /// Fewest usable images (default 3).
    pub min_views: usize,
    /// Images whose corners reproject worse than this are rejected, px (default 1.0).
    pub max_rms_px: f64,
}

impl ExtrinsicsParams {
    /// Parameters with the default acceptance rules.
    pub fn new(
        cols: u32,
        rows: u32,
        square_mm: f64,
        board_pose: BoardPose,
        intrinsics: Intrinsics,
    ) -> Self {
        ExtrinsicsParams {
            cols,
            rows,
            square_mm,
            pattern: Pattern::Chessboard,
            board_pose,
            intrinsics,
            min_views: 3,
            max_rms_px: 1.0,
        }
    }

    /// The board.
    pub fn target(&self) -> Target {
        Target {
            cols: self.cols,
            rows: self.rows,
            square_mm: self.square_mm,
            pattern: self.pattern,
        }
    }

    fn check(&self) -> Result<(), ExtrinsicsError> {
        let bad = |key: &str, reason: String| {
            Err(ExtrinsicsError::InvalidParams { key: key.into(), reason })
        };
        let board = format!("{}x{}", self.cols, self.rows);
        if !((2..=100).contains(&self.cols) && (2..=100).contains(&self.rows)) {
            return bad("--board", format!("{board}: 2..=100 inner corners each way"));
        }
        if let Some((key, reason)) = self.target().charuco_problem() {
            return bad(&format!("--{key}"), reason);
        }
        // A ChArUco board's ids fix its orientation; a chessboard's only an odd/even count.
        if self.pattern == Pattern::Chessboard && (self.cols + self.rows).is_multiple_of(2) {
            return bad("--board", format!("{board}: a half turn maps this pattern onto itself, so its orientation is ambiguous; use one odd and one even count (e.g. 9x6)"));
        }
        if !(self.square_mm.is_finite() && self.square_mm > 0.0) {
            return bad("--square", format!("{} mm must be positive", self.square_mm));
        }
        if self.min_views == 0 {
            return bad("--min-views", "must be at least 1".into());
        }
        Ok(())
    }
}

/// One image's estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtrinsicsView {
    /// The image's file name.
    pub name: String,
    /// RMS reprojection error of the board's corners, px.
    pub rms_px: f64,
    /// The camera's mount from this image alone.
    pub mount: Mount,
    /// Distance of this image's camera position from the result, mm.
    pub offset_mm: f64,
    /// Angle of this image's camera rotation from the result, degrees.
    pub offset_deg: f64,
}

/// The calibrated mount with its per-image evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtrinsicsReport {
    /// The camera's mount on the robot.
    pub mount: Mount,
    /// The images used.
    pub views: Vec<ExtrinsicsView>,
    /// The images left out.
    pub rejected: Vec<RejectedView>,
    /// RMS distance of the images' positions from the result, mm.
    pub spread_mm: f64,
    /// RMS angle of the images' rotations from the result, degrees.
    pub spread_deg: f64,
}

/// The images of `camera`'s folder of `dir`, by name.
pub fn read_camera_images(
    dir: &Path,
    camera: ExtrinsicsCamera,
) -> Result<Vec<(String, PathBuf, GrayImage)>, FolderError> {
    read_images(&dir.join(camera.folder()), camera.layout())
}

/// Why the image at `path` is left out when its board's corners reproject `rms_px` (RMS):
/// `None` when that is at most `max_rms_px` (a NaN error is not).
pub(crate) fn reprojection_problem(path: &Path, rms_px: f64, max_rms_px: f64) -> Option<String> {
    (rms_px.is_nan() || rms_px > max_rms_px).then(|| {
        format!("corners of {} reproject {rms_px:.3} px RMS (at most {max_rms_px})", path.display())
    })
}

/// Calibrate `camera`'s mount from the images in its folder of `dir`.
pub fn calibrate_extrinsics_dir(
    dir: &Path,
    camera: ExtrinsicsCamera,
    params: &ExtrinsicsParams,
) -> Result<ExtrinsicsReport, ExtrinsicsError> {
    params.check()?;
    let images = read_camera_images(dir, camera)?;
    calibrate_extrinsics(&dir.join(camera.folder()), &images, params)
}

/// Calibrate a camera's mount from `images` (name, path, image) of its folder `dir`.
pub fn calibrate_extrinsics(
    dir: &Path,
    images: &[(String, PathBuf, GrayImage)],
    params: &ExtrinsicsParams,
) -> Result<ExtrinsicsReport, ExtrinsicsError> {
    params.check()?;
    let k = &params.intrinsics;
    let robot_from_board = robot_from_board(&params.board_pose);
    let (mut estimates, mut rejected, mut found) = (Vec::new(), Vec::new(), 0usize);
    for (name, path, image) in images {
        if (image.width(), image.height()) != (k.width, k.height) {
            return Err(ExtrinsicsError::WrongSize {
                path: path.clone(),
                size: (image.width(), image.height()),
                expected: (k.width, k.height),
            });
        }
        let Some((board, corners)) = board_in_image(image, &params.target())? else {
            rejected.push(RejectedView {
                name: name.clone(),
                reason: format!("no {} found in {}", params.target().describe(), path.display()),
            });
            continue;
        };
        found += 1;
        let (camera_from_board, rms_px) = camera_from_points(&board, &corners, k)?;
        if let Some(reason) = reprojection_problem(path, rms_px, params.max_rms_px) {
            rejected.push(RejectedView { name: name.clone(), reason });
            continue;
        }
        estimates.push((name.clone(), rms_px, robot_from_board * camera_from_board.inverse()));
    }
    if found == 0 {
        return Err(ExtrinsicsError::NoBoardFound {
            dir: dir.to_path_buf(),
            board: params.target().describe(),
            images: images.len(),
        });
    }
    if estimates.len() < params.min_views {
        return Err(ExtrinsicsError::TooFewViews {
            dir: dir.to_path_buf(),
            usable: estimates.len(),
            min: params.min_views,
            rejected: rejected.len(),
        });
    }
    let isos: Vec<Isometry3<f64>> = estimates.iter().map(|e| e.2).collect();
    let result = robust_mean(&isos);
    let views: Vec<ExtrinsicsView> = estimates
        .into_iter()
        .map(|(name, rms_px, iso)| ExtrinsicsView {
            name,
            rms_px,
            mount: mount_from_isometry(&iso),
            offset_mm: (iso.translation.vector - result.translation.vector).norm(),
            offset_deg: iso.rotation.angle_to(&result.rotation).to_degrees(),
        })
        .collect();
    let rms = |f: fn(&ExtrinsicsView) -> f64| {
        (views.iter().map(|v| f(v).powi(2)).sum::<f64>() / views.len() as f64).sqrt()
    };
    Ok(ExtrinsicsReport {
        mount: mount_from_isometry(&result),
        spread_mm: rms(|v| v.offset_mm),
        spread_deg: rms(|v| v.offset_deg),
        views,
        rejected,
    })
}
