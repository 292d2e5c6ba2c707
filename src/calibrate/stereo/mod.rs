//! `calibrate stereo`: detected chessboards → intrinsics and distortion of each camera, the
//! pair's extrinsics, a rectification check, per-view errors and the rejected views. The
//! images: `DIR/left/NAME.png` and `DIR/right/NAME.png`, a view pair per name
//! ([`STEREO_LAYOUT`]).

mod error;
mod fragment;
mod simulate;
mod solve;

pub use error::StereoCalibError;
pub use fragment::stereo_fragment;
pub use simulate::{default_board_poses, render_board_views};

use super::core::folder::first_image;
use super::core::outliers::{kept, solve_without_outliers, OutlierRule};
use super::core::{
    detect, target::usable_ids, ImagePair, PairLayout, Pattern, RejectedView, Target,
};
use dsloc_hal::{GrayImage, Mount, StereoCalibration};
use opencv::core::Size;
use solve::{rodrigues, solve, Solution, Views};
use std::path::{Path, PathBuf};

/// The stereo pair's folders: `DIR/left/`, `DIR/right/`.
pub const STEREO_LAYOUT: PairLayout = PairLayout {
    folders: ["left", "right"],
    description: "left/ and right/ folders of PNG images, a pair per name",
};

/// Write `(left, right)` pairs in the layout [`calibrate_stereo_dir`] reads: `dir/left/NNN.png`,
/// `dir/right/NNN.png`.
pub fn write_pairs(
    dir: &Path,
    pairs: &[(GrayImage, GrayImage)],
) -> Result<Vec<PathBuf>, std::io::Error> {
    STEREO_LAYOUT.write(dir, pairs)
}

/// The board and the rules of a stereo calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoCalibParams {
    /// Inner corners along a board row.
    pub cols: u32,
    /// Inner corners along a board column.
    pub rows: u32,
    /// Side of one square, mm (sets the scale of the baseline).
    pub square_mm: f64,
    /// Chessboard or ChArUco.
    pub pattern: Pattern,
    /// Fewest usable view pairs a calibration is made from.
    pub min_views: usize,
    /// A view pair whose RMS error exceeds this many times the median is an outlier...
    pub outlier_factor: f64,
    /// ... unless its error is below this many pixels.
    pub outlier_floor_px: f64,
    /// Where the left camera sits on the robot (not observable from the images; copied into
    /// the result).
    pub left_mount: Mount,
}

impl StereoCalibParams {
    /// Parameters for a `cols × rows` board of `square_mm` squares: at least 6 views,
    /// outliers above 3 × the median error (and above 0.5 px), the simulated rig's mount.
    pub fn new(cols: u32, rows: u32, square_mm: f64) -> Self {
        StereoCalibParams {
            cols,
            rows,
            square_mm,
            pattern: Pattern::Chessboard,
            min_views: 6,
            outlier_factor: 3.0,
            outlier_floor_px: 0.5,
            left_mount: dsloc_hal::sim::default_rig().stereo.left_mount,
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

    fn check(&self) -> Result<(), StereoCalibError> {
        let bad = |key: &str, reason: String| {
            Err(StereoCalibError::InvalidParams { key: key.into(), reason })
        };
        if let Some((key, reason)) = self.target().charuco_problem() {
            return bad(key, reason);
        }
        if self.pattern == Pattern::Chessboard
            && (self.cols < 3 || self.rows < 3 || self.cols == self.rows)
        {
            return bad(
                "board",
                format!(
                    "{}x{}: needs at least 3 inner corners each way, and a different count \
                     each way (a square board's orientation is ambiguous)",
                    self.cols, self.rows
                ),
            );
        }
        if !(self.square_mm.is_finite() && self.square_mm > 0.0) {
            return bad("square", format!("{} mm must be a positive length", self.square_mm));
        }
        if self.min_views < 3 {
            return bad("min_views", format!("{} is below 3", self.min_views));
        }
        Ok(())
    }
}

/// One view pair's reprojection error after the stereo calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewError {
    /// The pair's file name.
    pub name: String,
    /// RMS reprojection error in the left image, px.
    pub rms_left_px: f64,
    /// RMS reprojection error in the right image, px.
    pub rms_right_px: f64,
}

/// The result of a stereo calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoCalibReport {
    /// The calibration, in the configuration's form (`rectified = false`).
    pub calibration: StereoCalibration,
    /// Per used view pair, its error.
    pub views: Vec<ViewError>,
    /// The view pairs left out.
    pub rejected: Vec<RejectedView>,
    /// RMS reprojection error of each camera's own calibration, px.
    pub rms_left_px: f64,
    /// See `rms_left_px`.
    pub rms_right_px: f64,
    /// RMS reprojection error of the stereo calibration, px.
    pub rms_stereo_px: f64,
    /// RMS row difference of matching corners after rectification, px (0 is perfect).
    pub rectified_row_rms_px: f64,
}

/// Read `dir` (in [`STEREO_LAYOUT`]) and calibrate the pair on it.
pub fn calibrate_stereo_dir(
    dir: &Path,
    params: &StereoCalibParams,
) -> Result<StereoCalibReport, StereoCalibError> {
    params.check()?;
    let pairs = STEREO_LAYOUT.read(dir)?;
    calibrate_stereo(&pairs, params, dir)
}

/// Calibrate on image pairs (left, right; all of one size); `dir` names them in errors.
pub fn calibrate_stereo(
    pairs: &[ImagePair],
    params: &StereoCalibParams,
    dir: &Path,
) -> Result<StereoCalibReport, StereoCalibError> {
    params.check()?;
    let first = &first_image(pairs, dir, STEREO_LAYOUT.description)?.images[0];
    let size = Size::new(first.width() as i32, first.height() as i32);
    let target = params.target();
    let mut rejected = Vec::new();
    let mut found = Vec::new(); // (name, corner ids, left corners, right corners)
    let mut any_board = false;
    for pair in pairs {
        let [left, right] = &pair.images;
        let (left, right) = (detect(left, &target)?, detect(right, &target)?);
        any_board |= left.is_some() || right.is_some();
        match (left, right) {
            (Some(l), Some(r)) => {
                let (ids, l, r) = l.common(&r);
                if usable_ids(&ids, &target) {
                    found.push((pair.name.clone(), ids, l, r));
                } else {
                    let reason = format!(
                        "only {} corners seen in both images, on fewer than two rows and \
                         columns or fewer than {}",
                        ids.len(),
                        target.min_corners()
                    );
                    rejected.push(RejectedView { name: pair.name.clone(), reason });
                }
            }
            (l, _) => {
                let [left_path, right_path] = &pair.paths;
                let missing = if l.is_none() { left_path } else { right_path };
                let reason = format!("no board found in {}", missing.display());
                rejected.push(RejectedView { name: pair.name.clone(), reason });
            }
        }
    }
    if !any_board {
        return Err(StereoCalibError::NoBoardFound {
            dir: dir.to_path_buf(),
            board: target.describe(),
            images: 2 * pairs.len(),
        });
    }
    let too_few = |usable: usize, rejected: usize| StereoCalibError::TooFewViews {
        dir: dir.to_path_buf(),
        usable,
        min: params.min_views,
        rejected,
    };
    let views = |keep: &[bool]| {
        let mut v = Views::default();
        for (_, ids, l, r) in kept(&found, keep) {
            v.object.push(ids.iter().map(|&id| target.corner_point(id)).collect());
            v.left.push(l.clone());
            v.right.push(r.clone());
        }
        v
    };
    // One round of outlier rejection on the per-view errors (a pair's: the worse of its two
    // images'), then a final solve without them.
    let rule = OutlierRule {
        factor: params.outlier_factor,
        floor: params.outlier_floor_px,
        min_views: params.min_views,
    };
    let names: Vec<&str> = found.iter().map(|(name, ..)| name.as_str()).collect();
    let (solution, keep) = solve_without_outliers(
        &names,
        &rule,
        |keep| Ok(solve(&views(keep), size)?),
        |s| s.per_view_px.iter().map(|&(l, r)| l.max(r)).collect(),
        too_few,
        &mut rejected,
    )?;
    let names = kept(&found, &keep).map(|(n, ..)| n.clone());
    Ok(report(solution, names, rejected, params))
}

fn report(
    s: Solution,
    names: impl Iterator<Item = String>,
    rejected: Vec<RejectedView>,
    params: &StereoCalibParams,
) -> StereoCalibReport {
    let views = names
        .zip(&s.per_view_px)
        .map(|(name, &(l, r))| ViewError { name, rms_left_px: l, rms_right_px: r })
        .collect();
    StereoCalibReport {
        calibration: StereoCalibration {
            left: s.left,
            right: s.right,
            rotation_right_from_left: rodrigues(&s.rotation),
            translation_right_from_left_mm: s.translation,
            left_mount: params.left_mount,
            rectified: false,
        },
        views,
        rejected,
        rms_left_px: s.rms_left_px,
        rms_right_px: s.rms_right_px,
        rms_stereo_px: s.rms_stereo_px,
        rectified_row_rms_px: s.rectified_row_rms_px,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_boards_and_tiny_view_counts_are_refused() {
        let p = StereoCalibParams::new(6, 6, 30.0);
        assert!(
            matches!(p.check(), Err(StereoCalibError::InvalidParams { key, .. }) if key == "board")
        );
        let p = StereoCalibParams { min_views: 2, ..StereoCalibParams::new(9, 6, 30.0) };
        assert!(p.check().is_err());
    }
}
