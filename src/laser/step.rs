//! One step of the laser path, as the localizer runs it: the current frame's profile, and the
//! evidence it gives about the last move against the previous profile.

use super::profile::{profile_from_frame, LaserError};
use super::tricp::{trimmed_icp, IcpEstimate, ModelTree, TricpError};
use super::uncertainty::icp_uncertainty;
use super::{LaserParams, Profile};
use dsloc_hal::{LaserCameraCalibration, LaserFrame, Pose2};

/// Why the laser path has no estimate for a step.
#[derive(Debug, Clone, thiserror::Error)]
pub enum LaserFailure {
    /// The frame gave no usable profile (blank, saturated, no stripe, too few points...).
    #[error(transparent)]
    Profile(#[from] LaserError),
    /// The camera gave no frame for the step (the capture's error).
    #[error("no laser frame: {0}")]
    NoFrame(String),
    /// There is no previous profile to match against (the first step).
    #[error("no previous laser profile to match against")]
    NoModel,
    /// Trimmed ICP could not run (too few points, non-finite input, no correspondences).
    #[error("trimmed ICP: {0}")]
    Icp(#[from] TricpError),
}

/// What the laser path hands to the fusion for one move.
#[derive(Debug, Clone)]
pub struct LaserEvidence {
    /// The estimate of the move, or why there is none.
    pub estimate: Result<IcpEstimate, LaserFailure>,
    /// U_icp (paper, Table 1); `no_evidence` (1) when there is no estimate, or it did not
    /// converge, or its geometry leaves a direction unobservable.
    pub uncertainty: f64,
}

/// Run the laser path on `frame`: its profile (the model of the next step, when there is one)
/// and the evidence about the move from the pose of `previous` to this one, starting TrICP
/// from `guess` (the move's odometry).
pub fn laser_step(
    previous: Option<&ModelTree>,
    frame: &LaserFrame,
    calib: &LaserCameraCalibration,
    guess: Pose2,
    params: &LaserParams,
) -> (Option<Profile>, LaserEvidence) {
    laser_step_on_share(previous, frame, calib, guess, params, 1.0)
}

/// [`laser_step`] matching only the middle `share` (0, 1] of the current profile against the
/// previous one: less overlap, as the overlap experiment (Fig. 5) and the U tables' bins
/// need. The returned profile is the whole one.
pub fn laser_step_on_share(
    previous: Option<&ModelTree>,
    frame: &LaserFrame,
    calib: &LaserCameraCalibration,
    guess: Pose2,
    params: &LaserParams,
    share: f64,
) -> (Option<Profile>, LaserEvidence) {
    let no_evidence = params.uncertainty.no_evidence;
    let profile = match profile_from_frame(
        frame,
        calib,
        &params.stripe,
        &params.triangulation,
        &params.profile,
    ) {
        Ok(p) => p,
        Err(e) => {
            let evidence = LaserEvidence { estimate: Err(e.into()), uncertainty: no_evidence };
            return (None, evidence);
        }
    };
    let estimate = match previous {
        None => Err(LaserFailure::NoModel),
        Some(model) if share >= 1.0 => {
            trimmed_icp(model, &profile, guess, &params.tricp).map_err(Into::into)
        }
        Some(model) => {
            let window = profile_window(&profile, share);
            trimmed_icp(model, &window, guess, &params.tricp).map_err(Into::into)
        }
    };
    let uncertainty = match &estimate {
        Ok(est) => icp_uncertainty(&params.uncertainty, est),
        Err(_) => no_evidence,
    };
    (Some(profile), LaserEvidence { estimate, uncertainty })
}

/// The middle `share` of `profile`'s points, with the corners seen in that window only.
pub fn profile_window(profile: &Profile, share: f64) -> Profile {
    let n = profile.points.len();
    if n == 0 {
        return profile.clone();
    }
    let keep = window_len(n, share);
    let from = (n - keep) / 2;
    let mut out = profile.clone();
    out.points = profile.points[from..from + keep].to_vec();
    // Segments index the full profile; a window has none of its own.
    out.segments.clear();
    let bearing = |z: f64, y: f64| y.atan2(z);
    let (lo, hi) = (&out.points[0], &out.points[keep - 1]);
    let (b0, b1) = (bearing(lo.z_mm, lo.y_mm), bearing(hi.z_mm, hi.y_mm));
    let (bmin, bmax) = (b0.min(b1), b0.max(b1));
    out.corners.retain(|c| (bmin..=bmax).contains(&bearing(c.z_mm, c.y_mm)));
    out
}

/// Points of a window of `share` on a profile of `n` points.
pub fn window_len(n: usize, share: f64) -> usize {
    if share >= 1.0 {
        return n;
    }
    ((n as f64 * share) as usize).clamp(1, n.max(1))
}
