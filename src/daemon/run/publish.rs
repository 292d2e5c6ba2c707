//! The loop's publish step: the pose and the step report to the services and the observer,
//! and everything of the step to the recording.

use super::{Daemon, DaemonError, Observer, StepEvent};
use crate::daemon::report::{pose_stamped, step_json, step_report};
use crate::ipc::PoseStamped;
use crate::localize::{Frames, Localized};
use dsloc_hal::{clock, Move, Odometry};
use std::time::{Duration, Instant};

impl Daemon<'_> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn publish(
        &mut self,
        frames: &Frames,
        localized: &Localized,
        moved: Option<&(Move, Odometry)>,
        t0: Instant,
        capture_time: Duration,
        attempt: u32,
        observer: &mut dyn Observer,
    ) -> Result<(), DaemonError> {
        let stamp = frames
            .laser
            .as_ref()
            .map(|f| f.meta.stamp)
            .or_else(|_| frames.stereo.as_ref().map(|f| f.meta.stamp))
            .unwrap_or_else(|_| clock::now());
        let accepted = localized.accepted.is_ok();
        let (pose, covariance) = if accepted {
            self.localizer.pose()
        } else {
            (self.localizer.dead_reckoning(), self.localizer.pose().1)
        };
        let mut report = step_report(self.step, stamp.0, moved, localized);
        report.capture_ms = capture_time.as_secs_f64() * 1e3;
        report.flags |= self.simulated;
        let mut stamped = pose_stamped(self.poses, stamp.0, &pose, &covariance, accepted);
        stamped.flags |= self.simulated;
        if let Err(e) = self.pose_out.publish(stamped) {
            tracing::warn!("{e}");
        }
        self.poses += 1;
        report.capture_to_publish_ms = t0.elapsed().as_secs_f64() * 1e3;
        if let Err(e) = self.step_out.publish(report) {
            tracing::warn!("{e}");
        }
        observer.step(&StepEvent { report: &report, localized, pose, moved: moved.copied() });
        if let Some(rec) = &mut self.recorder {
            if let Ok(f) = &frames.laser {
                rec.laser(f)?;
            }
            if let Ok(f) = &frames.stereo {
                rec.stereo(f)?;
            }
            if let Some(sim) = &self.sim {
                rec.truth(stamp, &sim.truth.get())?;
            }
            let refusal = localized.accepted.as_ref().err().map(|r| r.to_string());
            let mut value = step_json(&report, attempt, refusal);
            value["laser_frame_error"] =
                frames.laser.as_ref().err().map(ToString::to_string).into();
            value["stereo_frame_error"] =
                frames.stereo.as_ref().err().map(ToString::to_string).into();
            rec.json(crate::daemon::replay::STEP_TOPIC, stamp, &value)?;
            if let Some(p) = &localized.profile {
                let points: Vec<(f64, f64)> = p.points.iter().map(|q| (q.z_mm, q.y_mm)).collect();
                rec.laser_points(stamp, &points)?;
            }
            let flags = if accepted { 0 } else { PoseStamped::NOT_LOCALIZED };
            rec.pose(stamp, &pose, flags | self.simulated)?;
            rec.flush()?;
        }
        Ok(())
    }
}
