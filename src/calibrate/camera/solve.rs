//! One camera's OpenCV calibration on the detected corners: its intrinsics, errors and
//! their uncertainty.

use crate::calibrate::core::error::{cv, DetectionError};
use crate::calibrate::core::solve::{at, criteria, intrinsics};
use dsloc_hal::Intrinsics;
use opencv::core::{Mat, Point2f, Point3f, Size, Vector};
use opencv::prelude::*;

/// One camera on its own views.
#[derive(Debug)]
pub(crate) struct CameraSolution {
    pub(crate) intrinsics: Intrinsics,
    /// RMS reprojection error over all views, px.
    pub(crate) rms_px: f64,
    /// Each view's RMS reprojection error, px.
    pub(crate) per_view_px: Vec<f64>,
    /// Standard deviations of fx, fy, cx, cy as OpenCV estimates them, px.
    pub(crate) sigma_px: [f64; 4],
}

/// Calibrate one camera: its intrinsics, errors and their uncertainty.
pub(crate) fn solve_camera(
    object: &Vector<Vector<Point3f>>,
    image: &Vector<Vector<Point2f>>,
    size: Size,
) -> Result<CameraSolution, DetectionError> {
    let (mut k, mut d) = (Mat::default(), Mat::default());
    let (mut rvecs, mut tvecs) = (Vector::<Mat>::new(), Vector::<Mat>::new());
    let (mut std_in, mut std_ex, mut per_view) = (Mat::default(), Mat::default(), Mat::default());
    let rms_px = opencv::calib3d::calibrate_camera_extended(
        object,
        image,
        size,
        &mut k,
        &mut d,
        &mut rvecs,
        &mut tvecs,
        &mut std_in,
        &mut std_ex,
        &mut per_view,
        opencv::calib3d::CALIB_FIX_K3,
        criteria()?,
    )
    .map_err(cv("calibrateCamera"))?;
    let per_view_px =
        (0..per_view.rows()).map(|v| at(&per_view, v, 0)).collect::<Result<Vec<_>, _>>()?;
    let mut sigma_px = [0.0; 4];
    for (i, s) in sigma_px.iter_mut().enumerate() {
        *s = at(&std_in, i as i32, 0)?;
    }
    Ok(CameraSolution { intrinsics: intrinsics(&k, &d, size)?, rms_px, per_view_px, sigma_px })
}
