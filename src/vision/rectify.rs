//! Rectification: from the stereo calibration to a rig of two identical, row-aligned pinhole
//! cameras (OpenCV's stereoRectify), and the undistort-rectify maps, computed once.
//!
//! Images that arrive rectified (the simulator) are used as they are.

use dsloc_hal::problems::Problems;
use dsloc_hal::{GrayImage, Intrinsics, StereoCalibration};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};
use opencv::boxed_ref::BoxedRef;
use opencv::core::{Mat, Rect, Size};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

/// Rectification parameters (`[vision.rectify]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RectifyParams {
    /// stereoRectify's free scaling: 0 keeps only valid pixels (no black border, whose
    /// curved edge would give false features), 1 keeps every source pixel.
    pub alpha: f64,
}

impl Default for RectifyParams {
    fn default() -> Self {
        RectifyParams { alpha: 0.0 }
    }
}

impl RectifyParams {
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        p.check("alpha", (0.0..=1.0).contains(&self.alpha), "must be in [0, 1]");
        p.into_vec()
    }
}

/// The stereo calibration cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// Values are missing, out of range or inconsistent: every problem with its key.
    #[error("stereo calibration: {}", dsloc_hal::problems::joined(problems))]
    Invalid { problems: Vec<(String, String)> },
    /// OpenCV refused the calibration.
    #[error("stereo calibration: OpenCV {operation}: {message}")]
    OpenCv { operation: &'static str, message: String },
}

/// The rectified pair: both cameras share focal length `f` and the row centre `cy`; the right
/// one sits `baseline_mm` along the left one's x axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RectifiedRig {
    pub width: u32,
    pub height: u32,
    pub f: f64,
    pub cx_left: f64,
    pub cx_right: f64,
    pub cy: f64,
    pub baseline_mm: f64,
    /// Rectified left camera frame (OpenCV axes) → robot frame.
    pub robot_from_rectified: Isometry3<f64>,
}

impl RectifiedRig {
    /// Robot-frame point of a stereo match: left pixel `(u_left, v)`, right column `u_right`;
    /// `None` for a non-positive disparity.
    pub fn triangulate(&self, u_left: f64, v: f64, u_right: f64) -> Option<Vector3<f64>> {
        let disparity = u_left - u_right - (self.cx_left - self.cx_right);
        // NaN fails this too.
        if disparity.is_nan() || disparity <= 0.0 {
            return None;
        }
        let z = self.f * self.baseline_mm / disparity;
        let x = (u_left - self.cx_left) * z / self.f;
        let y = (v - self.cy) * z / self.f;
        Some((self.robot_from_rectified * Point3::new(x, y, z)).coords)
    }

    /// `[u_left, v, u_right]` of a robot-frame point; `None` unless it is in front.
    pub fn project(&self, p: &Vector3<f64>) -> Option<[f64; 3]> {
        let c = self.robot_from_rectified.inverse_transform_point(&Point3::from(*p));
        self.project_camera(&c.coords)
    }

    /// `[u_left, v, u_right]` of a point in the rectified left camera frame.
    pub fn project_camera(&self, c: &Vector3<f64>) -> Option<[f64; 3]> {
        if c.z.is_nan() || c.z < 1.0 {
            return None;
        }
        let inv = self.f / c.z;
        Some([
            c.x * inv + self.cx_left,
            c.y * inv + self.cy,
            (c.x - self.baseline_mm) * inv + self.cx_right,
        ])
    }

    /// Depth (along the optical axis) of a robot-frame point.
    pub fn depth_mm(&self, p: &Vector3<f64>) -> f64 {
        self.robot_from_rectified.inverse_transform_point(&Point3::from(*p)).z
    }
}

struct Maps {
    left: (Mat, Mat),
    right: (Mat, Mat),
}

/// Turns the pair as the cameras deliver it into the rectified pair.
pub struct Rectifier {
    rig: RectifiedRig,
    /// `None` when the images arrive rectified.
    maps: Option<Maps>,
}

impl std::fmt::Debug for Rectifier {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rectifier")
            .field("rig", &self.rig)
            .field("remaps", &self.maps.is_some())
            .finish()
    }
}

/// Which camera of the pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Rectifier {
    /// Check `calib` and compute the rectification and its maps (once).
    pub fn new(
        calib: &StereoCalibration,
        params: &RectifyParams,
    ) -> Result<Self, CalibrationError> {
        check(calib)?;
        if calib.rectified {
            return Ok(Rectifier { rig: rectified_rig(calib), maps: None });
        }
        let cv = |operation: &'static str| {
            move |e: opencv::Error| CalibrationError::OpenCv { operation, message: e.message }
        };
        let (k1, d1) = (camera_matrix(&calib.left), distortion(&calib.left));
        let (k2, d2) = (camera_matrix(&calib.right), distortion(&calib.right));
        let (k1, d1, k2, d2) = (
            k1.map_err(cv("Mat"))?,
            d1.map_err(cv("Mat"))?,
            k2.map_err(cv("Mat"))?,
            d2.map_err(cv("Mat"))?,
        );
        let r = calib.right_from_left();
        let rot = r.rotation.to_rotation_matrix().into_inner();
        let r_mat = mat3(&rot).map_err(cv("Mat"))?;
        let t = r.translation.vector;
        let t_mat = Mat::from_slice_2d(&[[t.x], [t.y], [t.z]]).map_err(cv("Mat"))?;
        let size = Size::new(calib.left.width as i32, calib.left.height as i32);
        let (mut r1, mut r2, mut p1, mut p2, mut q) =
            (Mat::default(), Mat::default(), Mat::default(), Mat::default(), Mat::default());
        let (mut roi1, mut roi2) = (Rect::default(), Rect::default());
        opencv::calib3d::stereo_rectify(
            &k1,
            &d1,
            &k2,
            &d2,
            size,
            &r_mat,
            &t_mat,
            &mut r1,
            &mut r2,
            &mut p1,
            &mut p2,
            &mut q,
            opencv::calib3d::CALIB_ZERO_DISPARITY,
            params.alpha,
            size,
            Some(&mut roi1),
            Some(&mut roi2),
        )
        .map_err(cv("stereoRectify"))?;
        let at =
            |m: &Mat, i: i32, j: i32| m.at_2d::<f64>(i, j).copied().map_err(cv("stereoRectify"));
        let f = at(&p1, 0, 0)?;
        let baseline_mm = -at(&p2, 0, 3)? / at(&p2, 0, 0)?;
        let mut r1n = Matrix3::zeros();
        for i in 0..3 {
            for j in 0..3 {
                r1n[(i, j)] = at(&r1, i as i32, j as i32)?;
            }
        }
        // X_rect = R1 · X_left, so robot ← rect = robot ← left · R1ᵀ.
        let rect_to_left =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r1n.transpose()));
        let robot_from_left = calib.left_mount.robot_from_camera();
        let rig = RectifiedRig {
            width: calib.left.width,
            height: calib.left.height,
            f,
            cx_left: at(&p1, 0, 2)?,
            cx_right: at(&p2, 0, 2)?,
            cy: at(&p1, 1, 2)?,
            baseline_mm,
            robot_from_rectified: robot_from_left
                * Isometry3::from_parts(Default::default(), rect_to_left),
        };
        if !(f.is_finite() && f > 0.0 && baseline_mm.is_finite() && baseline_mm > 0.0) {
            let key = "calibration.stereo.translation_right_from_left_mm".to_string();
            let reason = format!("rectification gave f = {f}, baseline = {baseline_mm} mm");
            return Err(CalibrationError::Invalid { problems: vec![(key, reason)] });
        }
        let map = |k: &Mat, d: &Mat, r: &Mat, p: &Mat| -> Result<(Mat, Mat), CalibrationError> {
            let (mut m1, mut m2) = (Mat::default(), Mat::default());
            opencv::calib3d::init_undistort_rectify_map(
                k,
                d,
                r,
                p,
                size,
                opencv::core::CV_16SC2,
                &mut m1,
                &mut m2,
            )
            .map_err(cv("initUndistortRectifyMap"))?;
            Ok((m1, m2))
        };
        let maps = Maps { left: map(&k1, &d1, &r1, &p1)?, right: map(&k2, &d2, &r2, &p2)? };
        Ok(Rectifier { rig, maps: Some(maps) })
    }

    /// The rectified pair's geometry.
    pub fn rig(&self) -> &RectifiedRig {
        &self.rig
    }

    /// True when images are remapped (the calibration is not already rectified).
    pub fn remaps(&self) -> bool {
        self.maps.is_some()
    }

    /// The rectified image of one camera, as an OpenCV matrix. The caller has checked the
    /// image size against the calibration.
    pub fn rectify(&self, side: Side, image: &GrayImage) -> opencv::Result<Mat> {
        let src = as_mat(image)?;
        let Some(maps) = &self.maps else {
            return src.try_clone();
        };
        let (m1, m2) = match side {
            Side::Left => &maps.left,
            Side::Right => &maps.right,
        };
        let mut dst = Mat::default();
        opencv::imgproc::remap(
            &src,
            &mut dst,
            m1,
            m2,
            opencv::imgproc::INTER_LINEAR,
            opencv::core::BORDER_CONSTANT,
            opencv::core::Scalar::all(0.0),
        )?;
        Ok(dst)
    }
}

/// A gray image as an OpenCV matrix, borrowing its pixels.
pub fn as_mat(image: &GrayImage) -> opencv::Result<BoxedRef<'_, Mat>> {
    Mat::new_rows_cols_with_data(image.height() as i32, image.width() as i32, image.as_slice())
}

/// A rectified matrix back as a gray image (for pictures and tests).
pub fn to_gray(mat: &Mat) -> opencv::Result<GrayImage> {
    let (w, h) = (mat.cols() as u32, mat.rows() as u32);
    let data = mat.data_bytes()?.to_vec();
    GrayImage::from_vec(w, h, data)
        .map_err(|e| opencv::Error::new(opencv::core::StsBadSize, e.to_string()))
}

fn camera_matrix(k: &Intrinsics) -> opencv::Result<Mat> {
    Mat::from_slice_2d(&[[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])
}

fn distortion(k: &Intrinsics) -> opencv::Result<Mat> {
    Mat::from_slice_2d(&[k.distortion])
}

fn mat3(m: &Matrix3<f64>) -> opencv::Result<Mat> {
    Mat::from_slice_2d(&[
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ])
}

fn rectified_rig(calib: &StereoCalibration) -> RectifiedRig {
    let (l, r) = (&calib.left, &calib.right);
    RectifiedRig {
        width: l.width,
        height: l.height,
        f: l.fx,
        cx_left: l.cx,
        cx_right: r.cx,
        cy: l.cy,
        baseline_mm: calib.baseline_mm(),
        robot_from_rectified: calib.left_mount.robot_from_camera(),
    }
}

/// Every problem of the calibration, in one typed error.
fn check(calib: &StereoCalibration) -> Result<(), CalibrationError> {
    let problems = calib.problems("calibration.stereo");
    if problems.is_empty() {
        Ok(())
    } else {
        Err(CalibrationError::Invalid { problems })
    }
}
