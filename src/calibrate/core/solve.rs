//! What the procedures' OpenCV calls share: one camera calibrated on its views, the solvers'
//! stopping rule, reading OpenCV's matrices into intrinsics, and a board's pose in a
//! calibrated camera (PnP).

use super::error::{cv, DetectionError};
use dsloc_hal::Intrinsics;
use nalgebra::Vector3;
use opencv::core::{Mat, Point2f, Point3f, Size, TermCriteria, TermCriteria_Type, Vector};
use opencv::prelude::*;

/// One camera calibrated on its own views, as OpenCV gives it.
#[derive(Debug)]
pub(crate) struct CameraFit {
    /// The camera matrix.
    pub(crate) k: Mat,
    /// The distortion coefficients.
    pub(crate) d: Mat,
    /// RMS reprojection error over all views, px.
    pub(crate) rms_px: f64,
    /// Each view's RMS reprojection error, px.
    pub(crate) per_view_px: Vec<f64>,
    /// Standard deviations of fx, fy, cx, cy as OpenCV estimates them, px.
    pub(crate) sigma_px: [f64; 4],
}

/// Calibrate one camera on its own views, k3 held at 0 (it is poorly observed from a few
/// board views and trades off against k1, k2).
pub(crate) fn fit_camera(
    object: &Vector<Vector<Point3f>>,
    image: &Vector<Vector<Point2f>>,
    size: Size,
) -> Result<CameraFit, DetectionError> {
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
    Ok(CameraFit { k, d, rms_px, per_view_px, sigma_px })
}

/// When OpenCV's calibration solvers stop: 100 iterations or a step below 1e-9.
pub(crate) fn criteria() -> Result<TermCriteria, DetectionError> {
    TermCriteria::new(TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32, 100, 1e-9)
        .map_err(cv("TermCriteria"))
}

/// Element `(i, j)` of a matrix of `f64`.
pub(crate) fn at(m: &Mat, i: i32, j: i32) -> Result<f64, DetectionError> {
    m.at_2d::<f64>(i, j).copied().map_err(cv("Mat::at"))
}

/// The intrinsics of camera matrix `k` and distortion `d` for images of `size`.
pub(crate) fn intrinsics(k: &Mat, d: &Mat, size: Size) -> Result<Intrinsics, DetectionError> {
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

/// The board's pose in the camera of `k` by iterative PnP from its points `object` (board
/// frame) seen at `image`: the rotation vector (radians) and the translation (mm).
pub(crate) fn solve_pnp(
    object: &Vector<Point3f>,
    image: &Vector<Point2f>,
    k: &Intrinsics,
) -> Result<(Vector3<f64>, Vector3<f64>), DetectionError> {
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
    let vector = |m: &Mat| -> Result<Vector3<f64>, DetectionError> {
        Ok(Vector3::new(at(m, 0, 0)?, at(m, 1, 0)?, at(m, 2, 0)?))
    };
    Ok((vector(&rvec)?, vector(&tvec)?))
}
