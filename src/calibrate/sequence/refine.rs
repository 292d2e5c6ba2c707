//! Refinement of the closed form of [`super::solve`]: Levenberg–Marquardt over X's
//! five free parameters (its rotation and horizontal position; the height stays as given, it
//! is not observable), W's six and, when the odometry is uncertain, a correction of each
//! image's pose, minimising the corners' reprojection error over all images plus the
//! odometry's error per step between consecutive images (weighted by its σ). The first image's
//! pose is held: it fixes the frame.
//!
//! Why the corrections: turns' pixels say little about the camera's yaw (only the straight
//! move does, through a lever of its length over the board's distance), while an odometry
//! heading error moves the board in the image a lot. Held exact, a 0.2° odometry error bends
//! the yaw by a degree; the closed form weighs the moves in mm and does not have that bias.

use super::project::reprojection_errors;
use super::solve::Observation;
use dsloc_hal::{Intrinsics, Pose2};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

/// The corners' noise the pixel residuals are weighed by against the odometry's σ, px.
const CORNER_SIGMA_PX: f64 = 0.1;

/// X: rotation (3), forward and left position (2); W: rotation (3), position (3).
const FIXED: usize = 11;

/// The odometry's error per step between consecutive images (σ), mm and radians.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OdometrySigma {
    pub mm: f64,
    pub rad: f64,
}

/// What the refinement gives: X, W and each image's corrected pose.
#[derive(Debug, Clone)]
pub(crate) struct Refined {
    pub robot_from_camera: Isometry3<f64>,
    pub world_from_board: Isometry3<f64>,
    pub poses: Vec<Pose2>,
}

/// Parameters that are positions (mm); the others are rotations (rad).
fn step_size(i: usize) -> f64 {
    let position = matches!(i, 3 | 4 | 8..=10) || (i >= FIXED && (i - FIXED) % 3 != 2);
    if position {
        1e-3
    } else {
        1e-6
    }
}

struct Problem<'a> {
    obs: &'a [Observation],
    board: &'a [Vector3<f64>],
    k: &'a Intrinsics,
    x0: Isometry3<f64>,
    w0: Isometry3<f64>,
    sigma: Option<OdometrySigma>,
}

impl Problem<'_> {
    fn len(&self) -> usize {
        FIXED + if self.sigma.is_some() { 3 * self.obs.len().saturating_sub(1) } else { 0 }
    }

    /// X, W and the poses moved by `p`.
    fn apply(&self, p: &[f64]) -> Refined {
        let turn =
            |a: usize| UnitQuaternion::from_scaled_axis(Vector3::new(p[a], p[a + 1], p[a + 2]));
        let robot_from_camera = Isometry3::from_parts(
            Translation3::from(self.x0.translation.vector + Vector3::new(p[3], p[4], 0.0)),
            turn(0) * self.x0.rotation,
        );
        let world_from_board = Isometry3::from_parts(
            Translation3::from(self.w0.translation.vector + Vector3::new(p[8], p[9], p[10])),
            turn(5) * self.w0.rotation,
        );
        let poses = self
            .obs
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let at = FIXED + 3 * i.saturating_sub(1);
                match p.get(at..at + 3) {
                    Some(&[dz, dy, dt]) if i > 0 => {
                        Pose2::new(o.pose.z_mm + dz, o.pose.y_mm + dy, o.pose.theta_rad + dt)
                    }
                    _ => o.pose,
                }
            })
            .collect();
        Refined { robot_from_camera, world_from_board, poses }
    }

    /// The weighted residuals: every corner (u, v), then each step's odometry error.
    fn residuals(&self, p: &[f64]) -> DVector<f64> {
        let r = self.apply(p);
        let (x, w) = (&r.robot_from_camera, &r.world_from_board);
        let mut out: Vec<f64> = Vec::new();
        for (o, pose) in self.obs.iter().zip(&r.poses) {
            let moved = Observation { pose: *pose, ..o.clone() };
            out.extend(
                reprojection_errors(&moved, self.board, self.k, x, w)
                    .into_iter()
                    .map(|e| e / CORNER_SIGMA_PX),
            );
        }
        if let Some(s) = self.sigma {
            for (k, (o, pose)) in self.obs.iter().zip(&r.poses).enumerate().skip(1) {
                let measured = self.obs[k - 1].pose.between(&o.pose);
                let got = r.poses[k - 1].between(pose);
                let dt = (got.theta_rad - measured.theta_rad + std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                out.extend([
                    (got.z_mm - measured.z_mm) / s.mm,
                    (got.y_mm - measured.y_mm) / s.mm,
                    dt / s.rad,
                ]);
            }
        }
        DVector::from_vec(out)
    }
}

/// X, W (and the poses, with `sigma`) refined from X0 and W0; never worse than them in the
/// weighted squared error. Without `sigma` the odometry is held exact.
pub(crate) fn refine(
    obs: &[Observation],
    board: &[Vector3<f64>],
    k: &Intrinsics,
    (x0, w0): (&Isometry3<f64>, &Isometry3<f64>),
    sigma: Option<OdometrySigma>,
) -> Refined {
    let problem = Problem { obs, board, k, x0: *x0, w0: *w0, sigma };
    let n = problem.len();
    let mut p = vec![0.0; n];
    let mut r = problem.residuals(&p);
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    for _ in 0..50 {
        let mut jac = DMatrix::<f64>::zeros(r.len(), n);
        for c in 0..n {
            let h = step_size(c);
            let (mut plus, mut minus) = (p.clone(), p.clone());
            plus[c] += h;
            minus[c] -= h;
            let d = (problem.residuals(&plus) - problem.residuals(&minus)) / (2.0 * h);
            jac.set_column(c, &d);
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &r;
        let mut accepted = None;
        while lambda < 1e12 {
            let mut a = jtj.clone();
            for d in 0..n {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let Some(ch) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = ch.solve(&(-&jtr));
            let trial: Vec<f64> = p.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            let tr = problem.residuals(&trial);
            let tc = tr.norm_squared();
            if tc.is_finite() && tc < cost {
                lambda = (lambda / 10.0).max(1e-12);
                accepted = Some((trial, tr, tc, step.norm()));
                break;
            }
            lambda *= 10.0;
        }
        let Some((trial, tr, tc, step)) = accepted else { break };
        let gain = cost - tc;
        (p, r, cost) = (trial, tr, tc);
        // Converged: the cost no longer falls, or the step is below a µm / µrad.
        if gain <= 1e-12 * cost.max(1e-12) || step < 1e-7 {
            break;
        }
    }
    problem.apply(&p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::extrinsics::pose::board_points_centred;
    use dsloc_hal::Mount;
    use nalgebra::Point3;

    /// Exact corners of a board seen by the simulated left camera at `mount` from `poses`.
    fn observations(mount: &Mount, poses: &[Pose2], k: &Intrinsics) -> Vec<Observation> {
        let x = mount.robot_from_camera();
        let w = Mount {
            position_mm: [1500.0, 60.0, 600.0],
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            roll_deg: 0.0,
        }
        .robot_from_camera();
        let board = board_points_centred(9, 6, 50.0);
        poses
            .iter()
            .map(|p| {
                let c = (p.to_isometry3() * x).inverse() * w;
                let corners = board
                    .iter()
                    .filter_map(|b| k.project(&(c * Point3::from(*b)).coords))
                    .map(|q| [q.x, q.y])
                    .collect();
                Observation { pose: *p, camera_from_board: c, corners }
            })
            .collect()
    }

    #[test]
    fn exact_corners_pull_a_wrong_start_to_the_mount() {
        let k = dsloc_hal::sim::default_rig().stereo.left;
        let truth = Mount {
            position_mm: [60.0, 50.0, 600.0],
            yaw_deg: 3.0,
            pitch_deg: 4.0,
            roll_deg: -1.0,
        };
        let poses = [
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(0.0, 0.0, 0.25),
            Pose2::new(0.0, 0.0, -0.25),
            Pose2::new(300.0, 0.0, 0.0),
            Pose2::new(300.0, 0.0, 0.2),
        ];
        let obs = observations(&truth, &poses, &k);
        let board = board_points_centred(9, 6, 50.0);
        let start = Mount { position_mm: [75.0, 40.0, 600.0], yaw_deg: 4.0, ..truth };
        let x0 = start.robot_from_camera();
        let w0 = crate::calibrate::sequence::solve::board_in_world(&obs, &x0);
        for sigma in [None, Some(OdometrySigma { mm: 1.0, rad: 0.2f64.to_radians() })] {
            let r = refine(&obs, &board, &k, (&x0, &w0), sigma);
            let x = truth.robot_from_camera();
            let mm = (r.robot_from_camera.translation.vector - x.translation.vector).norm();
            let deg = r.robot_from_camera.rotation.angle_to(&x.rotation).to_degrees();
            assert!(mm < 1e-3 && deg < 1e-5, "{sigma:?}: {mm} mm {deg}°");
            assert_eq!(r.poses.len(), poses.len());
        }
    }
}
