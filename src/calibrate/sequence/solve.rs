//! The closed form of planar hand-eye calibration (`dsloc calibrate extrinsics-sequence`).
//!
//! Per image i: P_i = world_from_robot (odometry), C_i = camera_from_board (PnP). The unknowns
//! X = robot_from_camera and W = world_from_board satisfy P_i X C_i = W. For a pair (i, j),
//! A = P_j⁻¹ P_i and B = C_j C_i⁻¹ satisfy A X = X B.
//!
//! - Rotation: A turns about the robot's vertical, so B turns about that vertical in camera
//!   axes (R_B = R_Xᵀ R_A R_X). The mean axis of the turns gives the camera's tilt R0 (pitch
//!   and roll); R_X = Rz(φ) R0 leaves the yaw φ.
//! - Translation: (R_A − I) t_X = R_X t_B − t_A. In the horizontal plane, with complex numbers,
//!   w·b − (a − 1)·x = t, where w = e^{iφ}, b = horizontal part of R0 t_B, a = e^{iα} (A's
//!   turn), t = A's translation and x = the camera's horizontal position: linear in (w, x).
//!   Turns alone leave (w, x) → (w·e^{iψ}, x·e^{iψ}) free; a straight move fixes it.
//! - The vertical part reads 0 = 0: the camera's height is not observable from planar motion
//!   and is given.

use crate::calibrate::extrinsics::mean::robust_mean;
use dsloc_hal::Pose2;
use nalgebra::{Complex, DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

/// Length that scales the camera position's columns of the least-squares system, so that its
/// singular values are in mm per radian of yaw (a metre of position weighs as a radian).
const POSITION_SCALE_MM: f64 = 1000.0;

/// One usable image: the robot's odometry pose, the board's pose in the camera and the
/// board's oriented corners, px.
#[derive(Debug, Clone)]
pub(crate) struct Observation {
    pub pose: Pose2,
    pub camera_from_board: Isometry3<f64>,
    pub corners: Vec<[f64; 2]>,
}

/// The motion between images `i` and `j`: `robot` = A = P_j⁻¹ P_i, `camera` = B = C_j C_i⁻¹.
#[derive(Debug, Clone)]
pub(crate) struct PairMotion {
    pub i: usize,
    pub j: usize,
    pub robot: Pose2,
    pub camera: Isometry3<f64>,
}

/// What the closed form needs besides the pairs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    /// Turns smaller than this give no rotation axis, rad.
    pub min_turn_rad: f64,
    /// The least yaw sensitivity accepted (smallest singular value), mm per radian.
    pub min_sensitivity_mm: f64,
    /// The camera's height above the floor, mm (not observable).
    pub height_mm: f64,
}

/// Why the closed form has no answer.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum SolveFailure {
    /// No pair turns by `min_turn_rad`; the largest turn, degrees.
    NoTurns { largest_deg: f64 },
    /// The yaw is unobservable: the largest translation and the yaw sensitivity, mm.
    NoStraightMove { largest_mm: f64, sensitivity_mm: f64 },
    /// |w| is far from 1: the board's motion and the odometry disagree in scale.
    Scale { ratio: f64 },
}

/// Every pair (i < j) of the observations.
pub(crate) fn pair_motions(obs: &[Observation]) -> Vec<PairMotion> {
    let mut out = Vec::new();
    for (i, a) in obs.iter().enumerate() {
        for (j, b) in obs.iter().enumerate().skip(i + 1) {
            out.push(PairMotion {
                i,
                j,
                robot: b.pose.between(&a.pose),
                camera: b.camera_from_board * a.camera_from_board.inverse(),
            });
        }
    }
    out
}

/// The largest turn of any pair, rad.
pub(crate) fn largest_turn(pairs: &[PairMotion]) -> f64 {
    pairs.iter().map(|p| p.robot.theta_rad.abs()).fold(0.0, f64::max)
}

/// X = robot_from_camera in closed form.
pub(crate) fn closed_form(
    pairs: &[PairMotion],
    limits: &Limits,
) -> Result<Isometry3<f64>, SolveFailure> {
    let largest_deg = largest_turn(pairs).to_degrees();
    // Each turn's axis, signed by the turn and weighted by its size (larger turns show the
    // axis better): Σ α·ω_B ≈ Σ α² · up.
    let mut sum = Vector3::zeros();
    for p in pairs.iter().filter(|p| p.robot.theta_rad.abs() >= limits.min_turn_rad) {
        sum += p.robot.theta_rad * p.camera.rotation.scaled_axis();
    }
    if largest_deg < limits.min_turn_rad.to_degrees() || sum.norm() < 1e-12 {
        return Err(SolveFailure::NoTurns { largest_deg });
    }
    let up = sum.normalize();
    let tilt = UnitQuaternion::rotation_between(&up, &Vector3::z()).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });

    let rows: Vec<(Complex<f64>, Complex<f64>, Complex<f64>)> = pairs
        .iter()
        .map(|p| {
            let tb = tilt * p.camera.translation.vector;
            let a = Complex::from_polar(1.0, p.robot.theta_rad);
            (Complex::new(tb.x, tb.y), a - 1.0, Complex::new(p.robot.z_mm, p.robot.y_mm))
        })
        .collect();
    let n = rows.len();
    let mut m = DMatrix::<f64>::zeros(2 * n, 4);
    let mut r = DVector::<f64>::zeros(2 * n);
    for (k, (b, d, t)) in rows.iter().enumerate() {
        let c = -d * POSITION_SCALE_MM;
        for (row, values, rhs) in
            [(2 * k, [b.re, -b.im, c.re, -c.im], t.re), (2 * k + 1, [b.im, b.re, c.im, c.re], t.im)]
        {
            for (col, v) in values.into_iter().enumerate() {
                m[(row, col)] = v;
            }
            r[row] = rhs;
        }
    }
    let largest_mm = rows.iter().map(|(_, _, t)| t.norm()).fold(0.0, f64::max);
    let svd = m.svd(true, true);
    let sensitivity_mm = svd.singular_values.min();
    if sensitivity_mm.is_nan() || sensitivity_mm < limits.min_sensitivity_mm {
        return Err(SolveFailure::NoStraightMove { largest_mm, sensitivity_mm });
    }
    let u = svd
        .solve(&r, 1e-12)
        .map_err(|_| SolveFailure::NoStraightMove { largest_mm, sensitivity_mm })?;
    let w = Complex::new(u[0], u[1]);
    let ratio = w.norm();
    if !(0.8..=1.25).contains(&ratio) {
        return Err(SolveFailure::Scale { ratio });
    }
    let w = w / ratio;
    // The position again with the yaw a unit: least squares of (a − 1)·x = w·b − t.
    let (mut num, mut den) = (Complex::new(0.0, 0.0), 0.0);
    for (b, d, t) in &rows {
        num += d.conj() * (w * b - t);
        den += d.norm_sqr();
    }
    let x = num / den;
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), w.arg()) * tilt;
    Ok(Isometry3::from_parts(Translation3::new(x.re, x.im, limits.height_mm), rotation))
}

/// How far A X = X B is from holding for `pair`: rotation, rad, and translation, mm.
pub(crate) fn pair_residual(pair: &PairMotion, x: &Isometry3<f64>) -> (f64, f64) {
    let lhs = pair.robot.to_isometry3() * x;
    let rhs = x * pair.camera;
    (lhs.rotation.angle_to(&rhs.rotation), (lhs.translation.vector - rhs.translation.vector).norm())
}

/// W = world_from_board: the robust mean of P_i X C_i over the images.
pub(crate) fn board_in_world(obs: &[Observation], x: &Isometry3<f64>) -> Isometry3<f64> {
    let each: Vec<Isometry3<f64>> =
        obs.iter().map(|o| o.pose.to_isometry3() * x * o.camera_from_board).collect();
    robust_mean(&each)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dsloc_hal::Mount;

    /// Exact observations of a board seen by a camera at `mount` from `poses`.
    fn observations(mount: &Mount, poses: &[Pose2]) -> (Isometry3<f64>, Vec<Observation>) {
        let x = mount.robot_from_camera();
        let w = Mount { position_mm: [1500.0, 80.0, 650.0], yaw_deg: 8.0, ..*mount }
            .robot_from_camera();
        let obs = poses
            .iter()
            .map(|p| Observation {
                pose: *p,
                camera_from_board: (p.to_isometry3() * x).inverse() * w,
                corners: Vec::new(),
            })
            .collect();
        (x, obs)
    }

    fn limits() -> Limits {
        Limits { min_turn_rad: 5f64.to_radians(), min_sensitivity_mm: 300.0, height_mm: 610.0 }
    }

    fn turns(degrees: &[f64]) -> Vec<Pose2> {
        degrees.iter().map(|d| Pose2::new(0.0, 0.0, d.to_radians())).collect()
    }

    #[test]
    fn exact_motions_give_the_mount_back() {
        let mount = Mount {
            position_mm: [70.0, 45.0, 610.0],
            yaw_deg: 4.0,
            pitch_deg: 7.0,
            roll_deg: -2.0,
        };
        let mut poses = turns(&[0.0, 15.0, -15.0]);
        poses.extend([Pose2::new(300.0, 0.0, 0.0), Pose2::new(300.0, 0.0, 0.2)]);
        let (x, obs) = observations(&mount, &poses);
        let pairs = pair_motions(&obs);
        let got = closed_form(&pairs, &limits()).unwrap();
        assert!((got.translation.vector - x.translation.vector).norm() < 1e-6, "{got} {x}");
        assert!(got.rotation.angle_to(&x.rotation) < 1e-9);
        assert!(pairs.iter().all(|p| pair_residual(p, &got).1 < 1e-6));
        let w = board_in_world(&obs, &got);
        let back = (poses[1].to_isometry3() * got).inverse() * w;
        assert!(
            (back.translation.vector - obs[1].camera_from_board.translation.vector).norm() < 1e-6
        );
    }

    #[test]
    fn turns_alone_or_no_turn_are_degenerate() {
        let mount =
            Mount { position_mm: [70.0, 45.0, 610.0], yaw_deg: 4.0, pitch_deg: 0.0, roll_deg: 0.0 };
        let (_, obs) = observations(&mount, &turns(&[0.0, 15.0, -15.0, 10.0]));
        let e = closed_form(&pair_motions(&obs), &limits()).unwrap_err();
        assert!(matches!(e, SolveFailure::NoStraightMove { .. }), "{e:?}");
        let straight = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(300.0, 0.0, 0.0)];
        let (_, obs) = observations(&mount, &straight);
        let e = closed_form(&pair_motions(&obs), &limits()).unwrap_err();
        assert!(matches!(e, SolveFailure::NoTurns { .. }), "{e:?}");
    }
}
