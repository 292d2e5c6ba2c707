//! The stereo pair's OpenCV calls on the detected corners: each camera's intrinsics, the
//! extrinsics with those intrinsics fixed, and the rectification check.

use crate::calibrate::core::error::{cv, DetectionError};
use crate::calibrate::core::solve::{at, criteria, fit_camera, intrinsics};
use dsloc_hal::Intrinsics;
use nalgebra::{Matrix3, Rotation3};
use opencv::core::{Mat, Point2f, Point3f, Size, Vector};
use opencv::prelude::*;

/// Corners of the accepted views: board points and both images' points, view by view.
#[derive(Debug, Default)]
pub(crate) struct Views {
    pub(crate) object: Vector<Vector<Point3f>>,
    pub(crate) left: Vector<Vector<Point2f>>,
    pub(crate) right: Vector<Vector<Point2f>>,
}

/// What the solver found.
#[derive(Debug)]
pub(crate) struct Solution {
    pub(crate) left: Intrinsics,
    pub(crate) right: Intrinsics,
    pub(crate) rotation: Matrix3<f64>,
    pub(crate) translation: [f64; 3],
    /// RMS reprojection error of each camera's own calibration, px.
    pub(crate) rms_left_px: f64,
    pub(crate) rms_right_px: f64,
    /// RMS of the stereo calibration over both images, px.
    pub(crate) rms_stereo_px: f64,
    /// Per view: the stereo RMS in the left and the right image, px.
    pub(crate) per_view_px: Vec<(f64, f64)>,
    /// RMS of the row difference of matching corners after rectification, px.
    pub(crate) rectified_row_rms_px: f64,
}

/// Calibrate both cameras, then the pair with their intrinsics fixed, then check the
/// rectification on the same corners.
pub(crate) fn solve(views: &Views, size: Size) -> Result<Solution, DetectionError> {
    let left = fit_camera(&views.object, &views.left, size)?;
    let right = fit_camera(&views.object, &views.right, size)?;
    let (rms_left_px, rms_right_px) = (left.rms_px, right.rms_px);
    let (mut k1, mut d1, mut k2, mut d2) = (left.k, left.d, right.k, right.d);
    let (mut r, mut t, mut e, mut f, mut per_view) =
        (Mat::default(), Mat::default(), Mat::default(), Mat::default(), Mat::default());
    let rms_stereo_px = opencv::calib3d::stereo_calibrate_extended(
        &views.object,
        &views.left,
        &views.right,
        &mut k1,
        &mut d1,
        &mut k2,
        &mut d2,
        size,
        &mut r,
        &mut t,
        &mut e,
        &mut f,
        &mut per_view,
        opencv::calib3d::CALIB_FIX_INTRINSIC,
        criteria()?,
    )
    .map_err(cv("stereoCalibrate"))?;
    let mut rotation = Matrix3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            rotation[(i, j)] = at(&r, i as i32, j as i32)?;
        }
    }
    let translation = [at(&t, 0, 0)?, at(&t, 1, 0)?, at(&t, 2, 0)?];
    let per_view_px = (0..per_view.rows())
        .map(|v| Ok((at(&per_view, v, 0)?, at(&per_view, v, 1)?)))
        .collect::<Result<Vec<_>, DetectionError>>()?;
    let rectified_row_rms_px = rectified_row_rms(views, [&k1, &d1, &k2, &d2], &r, &t, size)?;
    Ok(Solution {
        left: intrinsics(&k1, &d1, size)?,
        right: intrinsics(&k2, &d2, size)?,
        rotation,
        translation,
        rms_left_px,
        rms_right_px,
        rms_stereo_px,
        per_view_px,
        rectified_row_rms_px,
    })
}

/// Rectify with `stereoRectify` and measure how far matching corners are from one row.
fn rectified_row_rms(
    views: &Views,
    [k1, d1, k2, d2]: [&Mat; 4],
    r: &Mat,
    t: &Mat,
    size: Size,
) -> Result<f64, DetectionError> {
    let (mut r1, mut r2, mut p1, mut p2, mut q) =
        (Mat::default(), Mat::default(), Mat::default(), Mat::default(), Mat::default());
    opencv::calib3d::stereo_rectify(
        k1,
        d1,
        k2,
        d2,
        size,
        r,
        t,
        &mut r1,
        &mut r2,
        &mut p1,
        &mut p2,
        &mut q,
        opencv::calib3d::CALIB_ZERO_DISPARITY,
        0.0,
        size,
        None,
        None,
    )
    .map_err(cv("stereoRectify"))?;
    let (mut sum, mut n) = (0.0, 0usize);
    for (left, right) in views.left.iter().zip(views.right.iter()) {
        let (mut ul, mut ur) = (Vector::<Point2f>::new(), Vector::<Point2f>::new());
        opencv::calib3d::undistort_points(&left, &mut ul, k1, d1, &r1, &p1)
            .map_err(cv("undistortPoints"))?;
        opencv::calib3d::undistort_points(&right, &mut ur, k2, d2, &r2, &p2)
            .map_err(cv("undistortPoints"))?;
        for (a, b) in ul.iter().zip(ur.iter()) {
            sum += f64::from(a.y - b.y).powi(2);
            n += 1;
        }
    }
    Ok(if n == 0 { 0.0 } else { (sum / n as f64).sqrt() })
}

/// `rotation` as a Rodrigues vector, radians.
pub(crate) fn rodrigues(rotation: &Matrix3<f64>) -> [f64; 3] {
    let v = Rotation3::from_matrix(rotation).scaled_axis();
    [v.x, v.y, v.z]
}
