//! The pose's covariance along the steps.

use dsloc_hal::Pose2;
use nalgebra::Matrix3;

/// First-order covariance of `pose ⊕ motion` (Z, Y mm; θ rad).
pub(super) fn propagate(
    pose: &Pose2,
    motion: &Pose2,
    pose_cov: &Matrix3<f64>,
    motion_cov: &Matrix3<f64>,
) -> Matrix3<f64> {
    let (s, c) = pose.theta_rad.sin_cos();
    let (dz, dy) = (motion.z_mm, motion.y_mm);
    // z' = z + c·dz − s·dy, y' = y + s·dz + c·dy, θ' = θ + dθ
    let j_pose = Matrix3::new(1.0, 0.0, -s * dz - c * dy, 0.0, 1.0, c * dz - s * dy, 0.0, 0.0, 1.0);
    let j_motion = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    j_pose * pose_cov * j_pose.transpose() + j_motion * motion_cov * j_motion.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn covariance_grows_and_rotates_with_the_heading() {
        let step = Matrix3::from_diagonal(&nalgebra::Vector3::new(4.0, 1.0, 1e-4));
        let facing_left = Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let c = propagate(&facing_left, &Pose2::new(500.0, 0.0, 0.0), &Matrix3::zeros(), &step);
        // Facing +Y, the forward uncertainty (4 mm²) lies along the map's Y.
        assert!((c[(1, 1)] - 4.0).abs() < 1e-9 && (c[(0, 0)] - 1.0).abs() < 1e-9);
        // A heading error then moves the next step sideways: Z grows by 500² · σθ².
        let c2 = propagate(&Pose2::default(), &Pose2::new(500.0, 0.0, 0.0), &c, &Matrix3::zeros());
        assert!(c2[(1, 1)] > c[(1, 1)] + 500.0 * 500.0 * 1e-4 - 1e-6);
    }
}
