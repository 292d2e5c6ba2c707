//! Which reference pose each estimate pose is, by one of two orders:
//!
//! - **Scan index**, when both trajectories declare the scans of one log they are
//!   ([`ScanIndex`]: a CARMEN log declares its own, `dsloc scanmatch` writes it into its TUM
//!   files): pose and pose of the same scan. Refused when the logs differ (scan count or
//!   fingerprint), when a file holds more or fewer poses than it declares (edited), or when
//!   two poses of one scan carry different timestamps.
//! - **Timestamp**: each estimate pose and the reference pose nearest to it in time, within a
//!   tolerance, when each is the other's nearest (of two equally near, the earlier). Refused,
//!   instead of guessed, when the timestamps cannot tell poses apart: an estimate pose whose
//!   nearest reference time is shared by two reference poses, or two estimate poses of one
//!   timestamp that both want the same reference pose.
//!
//! `Auto` takes the scan index when both declare it, else the timestamps; also when both
//! declare it but the logs differ or a file was edited, saying so ([`Association::not_by_scan`]).

mod error;

pub use error::AssociationError;

use super::{ScanIndex, Trajectory};
use dsloc_hal::Pose2;

/// Largest difference of the timestamps of one scan in two files, s: both printed with six
/// decimals (half a unit each) at up to 10¹⁰ s (10⁻⁶ s of f64 rounding).
const SAME_SCAN_TIME_S: f64 = 2e-6;

/// Which order to associate by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AssociateBy {
    /// The scan index when both declare one, else the timestamps.
    #[default]
    Auto,
    /// The scan index; both must declare it.
    ScanIndex,
    /// The timestamps, whatever the files declare.
    Timestamp,
}

/// The order an association was made by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AssociatedBy {
    /// Both declare the scans of one log.
    ScanIndex,
    /// Nearest timestamps.
    #[default]
    Timestamp,
}

/// Reference and estimate poses matched, in the estimate's order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Association {
    pub reference: Vec<Pose2>,
    pub estimate: Vec<Pose2>,
    /// The estimate's timestamps of the matched poses.
    pub times: Vec<f64>,
    /// Estimate poses left without a reference pose.
    pub unmatched: usize,
    /// The order used.
    pub by: AssociatedBy,
    /// Why `Auto` went by time though both files declare their scans.
    pub not_by_scan: Option<Box<AssociationError>>,
}

impl Association {
    fn push(&mut self, reference: Pose2, estimate: Pose2, t: f64) {
        self.reference.push(reference);
        self.estimate.push(estimate);
        self.times.push(t);
    }
}

/// Associate `estimate` with `reference` by `by` (see the module docs); `tolerance_s` is the
/// largest time difference of poses matched by timestamp.
pub fn associate(
    reference: &Trajectory,
    estimate: &Trajectory,
    by: AssociateBy,
    tolerance_s: f64,
) -> Result<Association, AssociationError> {
    let declared = reference.scans.is_some() && estimate.scans.is_some();
    match by {
        AssociateBy::ScanIndex => associate_by_scan(reference, estimate),
        AssociateBy::Timestamp => associate_by_time(reference, estimate, tolerance_s),
        AssociateBy::Auto if !declared => associate_by_time(reference, estimate, tolerance_s),
        AssociateBy::Auto => match associate_by_scan(reference, estimate) {
            Err(
                e @ (AssociationError::DifferentLogs { .. }
                | AssociationError::CountMismatch { .. }),
            ) => match associate_by_time(reference, estimate, tolerance_s) {
                Ok(a) => Ok(Association { not_by_scan: Some(Box::new(e)), ..a }),
                Err(t) => {
                    Err(AssociationError::Neither { by_scan: Box::new(e), by_time: Box::new(t) })
                }
            },
            other => other,
        },
    }
}

/// Line `k` of a trajectory, 0 when unknown.
fn line(t: &Trajectory, k: usize) -> usize {
    t.lines.get(k).copied().unwrap_or(0)
}

/// The declared scans of `t`, checked against its pose count.
fn declared(t: &Trajectory) -> Result<&ScanIndex, AssociationError> {
    let index = t.scans.as_ref().ok_or(AssociationError::NotDeclared { path: t.path.clone() })?;
    if index.count != t.poses.len() {
        let (declared, found) = (index.count, t.poses.len());
        return Err(AssociationError::CountMismatch { path: t.path.clone(), declared, found });
    }
    Ok(index)
}

/// Pose and pose of the same scan.
pub fn associate_by_scan(
    reference: &Trajectory,
    estimate: &Trajectory,
) -> Result<Association, AssociationError> {
    let (ri, ei) = (declared(reference)?, declared(estimate)?);
    if !ri.same_log(ei) {
        return Err(AssociationError::DifferentLogs {
            reference: reference.path.clone(),
            reference_scans: Box::new(ri.clone()),
            estimate: estimate.path.clone(),
            estimate_scans: Box::new(ei.clone()),
        });
    }
    let mut out = Association { by: AssociatedBy::ScanIndex, ..Association::default() };
    for (k, e) in estimate.poses.iter().enumerate() {
        let matched = ei.scan(k).and_then(|scan| {
            let j = ri.pose_of(scan)?;
            Some((scan, j, reference.poses.get(j)?))
        });
        let Some((scan, j, r)) = matched else {
            out.unmatched += 1;
            continue;
        };
        if (r.t - e.t).abs() > SAME_SCAN_TIME_S {
            return Err(AssociationError::TimestampsDisagree {
                scan,
                estimate: estimate.path.clone(),
                estimate_line: line(estimate, k),
                estimate_t: e.t,
                reference: reference.path.clone(),
                reference_line: line(reference, j),
                reference_t: r.t,
            });
        }
        out.push(r.pose, e.pose, e.t);
    }
    Ok(out)
}

/// Each estimate pose and its nearest reference pose in time, when each is the other's
/// nearest within `tolerance_s`; ambiguity is an error (see the module docs).
pub fn associate_by_time(
    reference: &Trajectory,
    estimate: &Trajectory,
    tolerance_s: f64,
) -> Result<Association, AssociationError> {
    let refs = &reference.poses;
    let mut order: Vec<usize> = (0..refs.len()).collect();
    order.sort_by(|&a, &b| refs[a].t.total_cmp(&refs[b].t));
    let times: Vec<f64> = order.iter().map(|&k| refs[k].t).collect();
    // The nearest reference pose of each estimate pose within the tolerance, and its distance.
    let mut nearest: Vec<Option<(usize, f64)>> = Vec::with_capacity(estimate.poses.len());
    for (i, e) in estimate.poses.iter().enumerate() {
        let at = times.partition_point(|&t| t < e.t);
        let best = [at.checked_sub(1), Some(at)]
            .into_iter()
            .flatten()
            .filter_map(|k| Some((k, (times.get(k)? - e.t).abs())))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((k, dt)) = best.filter(|&(_, dt)| dt <= tolerance_s) else {
            nearest.push(None);
            continue;
        };
        let twin = [k.checked_sub(1), k.checked_add(1)]
            .into_iter()
            .flatten()
            .find(|&j| times.get(j) == times.get(k));
        if let Some(j) = twin {
            let mut lines = [line(reference, order[k]), line(reference, order[j])];
            lines.sort_unstable();
            return Err(AssociationError::AmbiguousReference {
                estimate: estimate.path.clone(),
                estimate_line: line(estimate, i),
                t: e.t,
                reference: reference.path.clone(),
                reference_lines: lines,
            });
        }
        nearest.push(Some((order[k], dt)));
    }
    // Each reference pose keeps its nearest estimate pose (of two as near, the earlier).
    let mut taker: Vec<Option<usize>> = vec![None; refs.len()];
    for (i, n) in nearest.iter().enumerate() {
        let Some((r, dt)) = *n else { continue };
        let Some(slot) = taker.get_mut(r) else { continue };
        match *slot {
            Some(j) if estimate.poses[j].t == estimate.poses[i].t => {
                return Err(AssociationError::AmbiguousEstimate {
                    estimate: estimate.path.clone(),
                    estimate_lines: [line(estimate, j), line(estimate, i)],
                    t: estimate.poses[i].t,
                    reference: reference.path.clone(),
                    reference_line: line(reference, r),
                });
            }
            Some(j) if nearest[j].is_some_and(|(_, dj)| dj <= dt) => {}
            _ => *slot = Some(i),
        }
    }
    let mut out = Association { by: AssociatedBy::Timestamp, ..Association::default() };
    for (i, (e, n)) in estimate.poses.iter().zip(&nearest).enumerate() {
        match n {
            Some((r, _)) if taker.get(*r) == Some(&Some(i)) => out.push(refs[*r].pose, e.pose, e.t),
            _ => out.unmatched += 1,
        }
    }
    Ok(out)
}
