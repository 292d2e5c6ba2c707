//! The OpenCV calibration calls on detected corners: each camera's intrinsics, the stereo
//! extrinsics with those intrinsics fixed, the rectification check, and a board's pose in a
//! calibrated camera (PnP).

use super::error::{cv, StereoCalibError};
use dsloc_hal::Intrinsics;
use nalgebra::{Matrix3, Rotation3, Vector3};
use opencv::core::{Mat, Point2f, Point3f, Size, TermCriteria, TermCriteria_Type, Vector};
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

/// The board's inner corners in its own plane (z = 0), in OpenCV's order: row by row.
pub(crate) fn board_points(cols: u32, rows: u32, square_mm: f64) -> Vector<Point3f> {
    let s = square_mm as f32;
    (0..rows)
        .flat_map(|j| (0..cols).map(move |i| Point3f::new(i as f32 * s, j as f32 * s, 0.0)))
        .collect()
}

fn criteria() -> Result<TermCriteria, StereoCalibError> {
    TermCriteria::new(TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32, 100, 1e-9)
        .map_err(cv("TermCriteria"))
}

/// One camera's calibration: camera matrix, distortion and RMS error.
fn calibrate_one(
    object: &Vector<Vector<Point3f>>,
    image: &Vector<Vector<Point2f>>,
    size: Size,
) -> Result<(Mat, Mat, f64), StereoCalibError> {
    let (mut k, mut d) = (Mat::default(), Mat::default());
    let (mut rvecs, mut tvecs) = (Vector::<Mat>::new(), Vector::<Mat>::new());
    // k3 is poorly observed from a few board views and trades off against k1, k2.
    let rms = opencv::calib3d::calibrate_camera(
        object,
        image,
        size,
        &mut k,
        &mut d,
        &mut rvecs,
        &mut tvecs,
        opencv::calib3d::CALIB_FIX_K3,
        criteria()?,
    )
    .map_err(cv("calibrateCamera"))?;
    Ok((k, d, rms))
}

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
) -> Result<CameraSolution, StereoCalibError> {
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

fn at(m: &Mat, i: i32, j: i32) -> Result<f64, StereoCalibError> {
    m.at_2d::<f64>(i, j).copied().map_err(cv("Mat::at"))
}

fn intrinsics(k: &Mat, d: &Mat, size: Size) -> Result<Intrinsics, StereoCalibError> {
    let coeffs: Vec<f64> = d.data_typed::<f64>().map_err(cv("Mat::data"))?.to_vec();
    let mut distortion = [0.0; 5];
    for (o, c) in distortion.iter_mut().zip(coeffs) {
        *o = c;
    }
    Ok(Intrinsics {
        width: size.width as u32,
        height: size.height as u32,
        fx: at(k, 0, 0)?,
        fy: at(k, 1, 1)?,
        cx: at(k, 0, 2)?,
        cy: at(k, 1, 2)?,
        distortion,
    })
}

/// Calibrate both cameras, then the pair with their intrinsics fixed, then check the
/// rectification on the same corners.
pub(crate) fn solve(views: &Views, size: Size) -> Result<Solution, StereoCalibError> {
    let (mut k1, mut d1, rms_left_px) = calibrate_one(&views.object, &views.left, size)?;
    let (mut k2, mut d2, rms_right_px) = calibrate_one(&views.object, &views.right, size)?;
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
        .collect::<Result<Vec<_>, StereoCalibError>>()?;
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
) -> Result<f64, StereoCalibError> {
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

/// The board's pose in the camera of `k` by iterative PnP from its points `object` (board
/// frame) seen at `image`: the rotation vector (radians) and the translation (mm).
pub(crate) fn solve_pnp(
    object: &Vector<Point3f>,
    image: &Vector<Point2f>,
    k: &Intrinsics,
) -> Result<(Vector3<f64>, Vector3<f64>), StereoCalibError> {
    let m = Mat::from_slice_2d(&[[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])
        .map_err(cv("Mat"))?;
    let d = Mat::from_slice(&k.distortion).map_err(cv("Mat"))?.try_clone().map_err(cv("Mat"))?;
    let (mut rvec, mut tvec) = (Mat::default(), Mat::default());
    opencv::calib3d::solve_pnp(
        object,
        image,
        &m,
        &d,
        &mut rvec,
        &mut tvec,
        false,
        opencv::calib3d::SOLVEPNP_ITERATIVE,
    )
    .map_err(cv("solvePnP"))?;
    let vector = |m: &Mat| -> Result<Vector3<f64>, StereoCalibError> {
        Ok(Vector3::new(at(m, 0, 0)?, at(m, 1, 0)?, at(m, 2, 0)?))
    };
    Ok((vector(&rvec)?, vector(&tvec)?))
}

/// `rotation` as a Rodrigues vector, radians.
pub(crate) fn rodrigues(rotation: &Matrix3<f64>) -> [f64; 3] {
    let v = Rotation3::from_matrix(rotation).scaled_axis();
    [v.x, v.y, v.z]
}
