//! The loop's look at `dsloc/goal`: each request checked ([`check_goal_request`]), the valid
//! ones given to the mission, the refused ones logged and noted in the status, at most
//! [`RefusalGate`]'s rate.

use super::{Daemon, Observer};
use crate::daemon::goal_request::{check_goal_request, refusal_note, GoalCommand};
use std::time::Instant;

impl Daemon<'_> {
    /// Goals received since the last look.
    pub(super) fn take_goals(&mut self, observer: &mut dyn Observer) {
        loop {
            let request = match self.goals_in.try_receive() {
                Ok(Some(request)) => request,
                Ok(None) => return,
                Err(e) => {
                    tracing::warn!("{e}");
                    return;
                }
            };
            let (robot, _) = self.localizer.pose();
            let limit = self.config.daemon.max_goal_distance_m;
            match check_goal_request(&request, &robot, limit) {
                Ok(GoalCommand::Cancel) => {
                    tracing::info!("goal {}: cancel every goal", request.sequence);
                    self.mission.cancel();
                }
                Ok(GoalCommand::GoTo(goal)) => {
                    let yaw = if request.use_yaw == 1 {
                        format!(", yaw {:.1}°", request.yaw_rad.to_degrees())
                    } else {
                        String::new()
                    };
                    tracing::info!(
                        "goal {}: go to x {:.3} m, y {:.3} m{yaw}",
                        request.sequence,
                        request.x_m,
                        request.y_m
                    );
                    self.mission.push(goal);
                }
                Err(refused) => {
                    let Some(unsaid) = self.refusals.admit(Instant::now()) else { continue };
                    let note = refusal_note(request.sequence, &refused);
                    if unsaid > 0 {
                        tracing::warn!("{note} ({unsaid} more goals refused before it, unlogged)");
                    } else {
                        tracing::warn!("{note}");
                    }
                    self.publish_status(&note, observer);
                }
            }
        }
    }
}
