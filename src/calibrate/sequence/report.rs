//! The report of `dsloc calibrate extrinsics-sequence`: the mount, and the evidence that it
//! fits every image and every pair of moves.

use super::project::reprojection_rms;
use super::refine::Refined;
use super::solve::{pair_residual, Observation, PairMotion};
use crate::calibrate::core::BoardPose;
use crate::calibrate::core::RejectedView;
use crate::calibrate::extrinsics::pose::mount_from_isometry;
use dsloc_hal::{Intrinsics, Mount, Pose2};
use nalgebra::Vector3;

/// One used image under the final mount and board pose.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceView {
    /// The image's file name.
    pub name: String,
    /// The robot's odometry pose for it.
    pub pose: Pose2,
    /// RMS reprojection error of the board's corners after PnP on this image alone, px.
    pub pnp_rms_px: f64,
    /// RMS reprojection error of the corners with the board where the mount, the corrected
    /// pose and the board's one pose in the world put it, px: how well the solution explains
    /// the image (how far the odometry was off is the correction).
    pub rms_px: f64,
    /// How far the refinement moved this image's odometry pose, mm.
    pub correction_mm: f64,
    /// How far the refinement turned this image's odometry pose, degrees.
    pub correction_deg: f64,
}

/// How well A X = X B holds for one pair of images under the final mount.
#[derive(Debug, Clone, PartialEq)]
pub struct SequencePair {
    /// The earlier image's name.
    pub first: String,
    /// The later image's name.
    pub second: String,
    /// The robot's turn between them (odometry), degrees.
    pub turn_deg: f64,
    /// The robot's translation between them (odometry), mm.
    pub move_mm: f64,
    /// Rotation residual, degrees.
    pub rotation_deg: f64,
    /// Translation residual, mm.
    pub translation_mm: f64,
}

/// The calibrated mount with its per-image and per-pair evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceReport {
    /// The camera's mount on the robot; its height is `height_mm`, as given.
    pub mount: Mount,
    /// The mount of the closed form, before the refinement.
    pub closed_form: Mount,
    /// Whether the closed form was refined on the corners' pixels.
    pub refined: bool,
    /// The camera's height above the floor used, mm (not observable from planar motion).
    pub height_mm: f64,
    /// Where the board stood, in the poses' frame (its height relative to `height_mm`).
    pub board: BoardPose,
    /// The images used.
    pub views: Vec<SequenceView>,
    /// The images left out.
    pub rejected: Vec<RejectedView>,
    /// Every pair of used images.
    pub pairs: Vec<SequencePair>,
    /// RMS reprojection error over all corners of all used images, px.
    pub rms_px: f64,
    /// RMS of the pairs' translation residuals, mm.
    pub pair_rms_mm: f64,
    /// RMS of the pairs' rotation residuals, degrees.
    pub pair_rms_deg: f64,
}

/// What the solver found, for [`build_report`].
#[derive(Debug)]
pub(crate) struct Solution<'a> {
    pub obs: &'a [Observation],
    pub names: &'a [String],
    pub pnp_rms_px: &'a [f64],
    pub pairs: &'a [PairMotion],
    pub board: &'a [Vector3<f64>],
    pub intrinsics: &'a Intrinsics,
    pub result: Refined,
    pub closed_form: Mount,
    pub height_mm: f64,
    pub refined: bool,
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

/// The report of solution `s`, with the images `rejected` before solving.
pub(crate) fn build_report(s: &Solution<'_>, rejected: Vec<RejectedView>) -> SequenceReport {
    let (x, w) = (&s.result.robot_from_camera, &s.result.world_from_board);
    let views: Vec<SequenceView> = s
        .obs
        .iter()
        .zip(s.names)
        .zip(s.pnp_rms_px)
        .zip(&s.result.poses)
        .map(|(((o, name), &pnp_rms_px), fixed)| SequenceView {
            name: name.clone(),
            pose: o.pose,
            pnp_rms_px,
            // Under the corrected pose: how well the solution explains the image (the
            // odometry's disagreement is the correction).
            rms_px: reprojection_rms(
                &Observation { pose: *fixed, ..o.clone() },
                s.board,
                s.intrinsics,
                x,
                w,
            ),
            correction_mm: (fixed.z_mm - o.pose.z_mm).hypot(fixed.y_mm - o.pose.y_mm),
            correction_deg: (fixed.theta_rad - o.pose.theta_rad).to_degrees(),
        })
        .collect();
    let name = |i: usize| s.names.get(i).cloned().unwrap_or_default();
    let pairs: Vec<SequencePair> = s
        .pairs
        .iter()
        .map(|p| {
            let (rot, trans) = pair_residual(p, x);
            SequencePair {
                first: name(p.i),
                second: name(p.j),
                turn_deg: p.robot.theta_rad.to_degrees(),
                move_mm: p.robot.z_mm.hypot(p.robot.y_mm),
                rotation_deg: rot.to_degrees(),
                translation_mm: trans,
            }
        })
        .collect();
    let b = mount_from_isometry(w);
    SequenceReport {
        mount: mount_from_isometry(x),
        closed_form: s.closed_form,
        refined: s.refined,
        height_mm: s.height_mm,
        board: BoardPose {
            center_mm: b.position_mm,
            yaw_deg: b.yaw_deg,
            pitch_deg: b.pitch_deg,
            roll_deg: b.roll_deg,
        },
        rms_px: rms(views.iter().map(|v| v.rms_px)),
        pair_rms_mm: rms(pairs.iter().map(|p| p.translation_mm)),
        pair_rms_deg: rms(pairs.iter().map(|p| p.rotation_deg)),
        views,
        rejected,
        pairs,
    }
}
