//! `calibrate laser`: the laser plane of the range finder, in the laser camera's frame, from
//! views of a chessboard crossed by the laser line. Per view: the board's pose from its
//! corners in the laser-off image (PnP with the configured intrinsics), the stripe from the
//! pipeline's own extractor on the laser-on/laser-off pair, each stripe pixel's undistorted ray
//! met with the board plane (inside the square pattern only). One robust plane through all
//! views' points, views far off it rejected.
//!
//! The images: `DIR/off/NAME.png` (laser off: the board's pattern) and `DIR/on/NAME.png`
//! (laser on: pattern and stripe), one view per name ([`LASER_LAYOUT`]).

mod error;
mod fit;
mod fragment;
mod simulate;
mod view;

pub use error::LaserCalibError;
pub use fragment::laser_fragment;
pub use simulate::{calibration_exposure, default_laser_board_poses, render_laser_board_views};

use super::core::folder::first_image;
use super::core::outliers::{flag_outliers, OutlierRule};
use super::core::{ImagePair, PairLayout, RejectedView};
use crate::laser::stripe::StripeParams;
use dsloc_hal::{GrayImage, Intrinsics, LaserPlane};
use fit::{fit_plane, fit_plane_trimmed, PlaneFit};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use view::{board_points_in_view, ViewOutcome};

/// The laser camera's folders: `DIR/off/` (laser off), `DIR/on/` (laser on).
pub const LASER_LAYOUT: PairLayout = PairLayout {
    folders: ["off", "on"],
    description: "off/ and on/ folders of PNG images: a laser-off and a laser-on image per view",
};

/// Write `(off, on)` views in the layout [`calibrate_laser_dir`] reads: `dir/off/NNN.png`,
/// `dir/on/NNN.png`.
pub fn write_laser_views(
    dir: &Path,
    views: &[(GrayImage, GrayImage)],
) -> Result<Vec<PathBuf>, std::io::Error> {
    LASER_LAYOUT.write(dir, views)
}

/// The board, the camera and the rules of a laser-plane calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserCalibParams {
    /// Inner corners along a board row.
    pub cols: u32,
    /// Inner corners along a board column.
    pub rows: u32,
    /// Side of one square, mm (sets the plane's distance).
    pub square_mm: f64,
    /// The laser camera's intrinsics and distortion (`[calibration.laser.intrinsics]`).
    pub intrinsics: Intrinsics,
    /// Stripe extraction, as the pipeline does it (`[laser.stripe]`).
    pub stripe: StripeParams,
    /// Fewest usable views (two boards at different tilts or distances determine the plane).
    pub min_views: usize,
    /// Fewest stripe points on the board for a view to count.
    pub min_points: usize,
    /// A view whose RMS distance from the plane exceeds this many times the median...
    pub outlier_factor: f64,
    /// ... and this many mm is an outlier.
    pub outlier_floor_mm: f64,
    /// The points must lie at least this far (RMS, mm) from their best line.
    pub min_line_spread_mm: f64,
}

impl LaserCalibParams {
    /// Parameters for a `cols × rows` board of `square_mm` squares seen by a camera of
    /// `intrinsics`: the default stripe extraction, at least 3 views of 20 points, outliers
    /// above 3 × the median residual (and 0.5 mm), points spread 20 mm off one line.
    pub fn new(cols: u32, rows: u32, square_mm: f64, intrinsics: Intrinsics) -> Self {
        LaserCalibParams {
            cols,
            rows,
            square_mm,
            intrinsics,
            stripe: StripeParams::default(),
            min_views: 3,
            min_points: 20,
            outlier_factor: 3.0,
            outlier_floor_mm: 0.5,
            min_line_spread_mm: 20.0,
        }
    }

    fn check(&self) -> Result<(), LaserCalibError> {
        let bad = |key: &str, reason: String| {
            Err(LaserCalibError::InvalidParams { key: key.into(), reason })
        };
        if self.cols < 3 || self.rows < 3 {
            let (c, r) = (self.cols, self.rows);
            return bad("board", format!("{c}x{r}: needs at least 3 inner corners each way"));
        }
        if !(self.square_mm.is_finite() && self.square_mm > 0.0) {
            return bad("square", format!("{} mm must be a positive length", self.square_mm));
        }
        if self.min_views < 2 {
            return bad(
                "min_views",
                format!("{}: one board does not determine a plane", self.min_views),
            );
        }
        let problems = self.intrinsics.problems("calibration.laser.intrinsics");
        if let Some((key, reason)) = problems.into_iter().next() {
            return bad(&key, reason);
        }
        if let Some((key, reason)) = self.stripe.validate("laser.stripe").into_iter().next() {
            return bad(&key, reason);
        }
        Ok(())
    }
}

/// One used view: its stripe points on the board and their distance from the plane.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserViewResidual {
    /// The view's file name.
    pub name: String,
    /// Stripe points on the board (camera frame) in this view.
    pub points: usize,
    /// Of them, those the trimmed fit kept.
    pub inliers: usize,
    /// RMS distance of the kept points from the fitted plane, mm.
    pub rms_mm: f64,
}

/// The result of a laser-plane calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserCalibReport {
    /// The plane in the laser camera's frame, as `[calibration.laser.laser_plane]` holds it
    /// (unit normal, positive distance).
    pub plane: LaserPlane,
    /// Per used view, its points and residual.
    pub views: Vec<LaserViewResidual>,
    /// The views left out, and why.
    pub rejected: Vec<RejectedView>,
    /// RMS distance of all kept points from the plane, mm.
    pub rms_mm: f64,
    /// RMS distance of the points from their best line, mm (how well the plane is held).
    pub line_spread_mm: f64,
}

/// Read `dir` (in [`LASER_LAYOUT`]) and calibrate the laser plane on it.
pub fn calibrate_laser_dir(
    dir: &Path,
    params: &LaserCalibParams,
) -> Result<LaserCalibReport, LaserCalibError> {
    params.check()?;
    let views = LASER_LAYOUT.read(dir)?;
    calibrate_laser(&views, params, dir)
}

/// Calibrate on views (laser off, laser on; all of one size); `dir` names them in errors.
pub fn calibrate_laser(
    views: &[ImagePair],
    params: &LaserCalibParams,
    dir: &Path,
) -> Result<LaserCalibReport, LaserCalibError> {
    params.check()?;
    let first = first_image(views, dir, LASER_LAYOUT.description)?;
    let k = &params.intrinsics;
    let size = (first.images[0].width(), first.images[0].height());
    if size != (k.width, k.height) {
        let (path, calibrated) = (first.paths[0].clone(), (k.width, k.height));
        return Err(LaserCalibError::WrongSize { path, size, calibrated });
    }
    let mut rejected = Vec::new();
    let mut found = Vec::new(); // (name, points)
    let mut boards = 0usize;
    for view in views {
        match board_points_in_view(view, params)? {
            ViewOutcome::Points(points) => {
                boards += 1;
                found.push((view.name.clone(), points));
            }
            ViewOutcome::Rejected { board_found, reason } => {
                boards += usize::from(board_found);
                rejected.push(RejectedView { name: view.name.clone(), reason });
            }
        }
    }
    if boards == 0 {
        return Err(LaserCalibError::NoBoardFound {
            dir: dir.to_path_buf(),
            cols: params.cols,
            rows: params.rows,
            images: views.len(),
        });
    }
    if found.is_empty() {
        return Err(LaserCalibError::NoStripe { dir: dir.to_path_buf(), views: boards });
    }
    let too_few = |usable: usize, rejected: usize| LaserCalibError::TooFewViews {
        dir: dir.to_path_buf(),
        usable,
        min: params.min_views,
        rejected,
    };
    if found.len() < params.min_views {
        return Err(too_few(found.len(), rejected.len()));
    }
    let all = |found: &[(String, Vec<Vector3<f64>>)]| -> Vec<Vector3<f64>> {
        found.iter().flat_map(|(_, p)| p.iter().copied()).collect()
    };
    let undetermined = |fit: &PlaneFit, views: usize| LaserCalibError::Undetermined {
        dir: dir.to_path_buf(),
        views,
        spread_mm: fit.line_spread_mm,
        min_mm: params.min_line_spread_mm,
    };
    let fit = fit_plane(&all(&found)).ok_or_else(|| too_few(0, rejected.len()))?;
    if fit.line_spread_mm < params.min_line_spread_mm {
        return Err(undetermined(&fit, found.len()));
    }
    // One round of view rejection on the per-view residuals of a trimmed fit.
    let (fit, _) = fit_plane_trimmed(&all(&found), 3.0, 0.05).unwrap_or((fit, Vec::new()));
    let errors: Vec<f64> = found.iter().map(|(_, p)| fit.rms(p)).collect();
    let rule = OutlierRule {
        factor: params.outlier_factor,
        floor: params.outlier_floor_mm,
        min_views: params.min_views,
    };
    let limit = rule.limit(&errors);
    let reason = |e: f64| format!("outlier: {e:.3} mm RMS from the plane, above {limit:.3} mm");
    let names: Vec<&str> = found.iter().map(|(name, _)| name.as_str()).collect();
    let keep = flag_outliers(&names, &errors, limit, reason, &mut rejected);
    let kept: Vec<_> = found.into_iter().zip(keep).filter_map(|(f, k)| k.then_some(f)).collect();
    if kept.len() < rule.min_views {
        return Err(too_few(kept.len(), rejected.len()));
    }
    let points = all(&kept);
    let (fit, keep) =
        fit_plane_trimmed(&points, 3.0, 0.05).ok_or_else(|| too_few(0, rejected.len()))?;
    if fit.line_spread_mm < params.min_line_spread_mm {
        return Err(undetermined(&fit, kept.len()));
    }
    Ok(report(&fit, &kept, &keep, rejected))
}

fn report(
    fit: &PlaneFit,
    kept: &[(String, Vec<Vector3<f64>>)],
    keep: &[bool],
    rejected: Vec<RejectedView>,
) -> LaserCalibReport {
    let mut flags = keep.iter().copied();
    let mut inliers_all = Vec::new();
    let views = kept
        .iter()
        .map(|(name, points)| {
            let inliers: Vec<Vector3<f64>> =
                points.iter().filter(|_| flags.next().unwrap_or(false)).copied().collect();
            inliers_all.extend_from_slice(&inliers);
            LaserViewResidual {
                name: name.clone(),
                points: points.len(),
                inliers: inliers.len(),
                rms_mm: fit.rms(&inliers),
            }
        })
        .collect();
    let n = fit.normal;
    LaserCalibReport {
        plane: LaserPlane { normal: [n.x, n.y, n.z], distance_mm: fit.distance_mm },
        views,
        rejected,
        rms_mm: fit.rms(&inliers_all),
        line_spread_mm: fit.line_spread_mm,
    }
}
