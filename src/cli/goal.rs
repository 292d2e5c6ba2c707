//! `dsloc goal --x M --y M [--yaw DEG]` and `dsloc goal --cancel`: send one [`GoalRequest`] on
//! `dsloc/goal`.
//!
//! The service keeps no history, and iceoryx2 0.10 delivers a sample only to a subscriber that
//! exists when it is sent **and** that looks for samples while the publisher still exists: a
//! subscriber reading after the publisher is gone never sees it (measured: a goal sent during a
//! move by a publisher that left at once was lost). The daemon looks for goals between two
//! steps, right before it enters `capture`, and every 20 ms while `idle`. So this command
//! refuses to send when no process has the service open under the prefix, and after sending it
//! keeps its publisher until `dsloc/status` shows the daemon took the goal: a `capture`
//! transition, or 100 ms after an `idle` one; `stopped` means it was lost, a `goal N refused`
//! note that the daemon refused it (too far from the robot, say). Then it stays
//! 200 ms more for other subscribers (`dsloc echo goal`, polling every 10 ms). Without either
//! within `--wait` seconds (an idle daemon makes no transition on a cancel, a long move none
//! until it ends) it ends with a warning.

use crate::daemon::refusal_reason;
use crate::ipc::{DaemonState, GoalRequest, Ipc, StatusReport, TopicSubscriber, GOAL_SERVICE};
use anyhow::Context;
use dsloc_hal::Pose2;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How long the publisher stays after the daemon took the goal, for other subscribers.
const LINGER: Duration = Duration::from_millis(200);

#[derive(Debug, clap::Args)]
pub(super) struct GoalArgs {
    /// Goal position forward of the start pose, metres (map frame, REP-103 x).
    #[arg(long, required_unless_present = "cancel", allow_negative_numbers = true)]
    x: Option<f64>,
    /// Goal position left of the start pose, metres (map frame, REP-103 y).
    #[arg(long, required_unless_present = "cancel", allow_negative_numbers = true)]
    y: Option<f64>,
    /// Heading to turn to at the goal, degrees counter-clockwise (default: any heading).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "cancel")]
    yaw: Option<f64>,
    /// Cancel every goal (the route's too): the robot stands and waits.
    #[arg(long, conflicts_with_all = ["x", "y"])]
    cancel: bool,
    /// iceoryx2 prefix of the shared-memory resources (the daemon's `--ipc-prefix`).
    #[arg(long)]
    prefix: Option<String>,
    /// The request's sequence number, echoed in the daemon's log (default: Unix time, ms).
    #[arg(long)]
    sequence: Option<u64>,
    /// Wait at most this many seconds for the daemon to take the goal (the publisher must stay
    /// until it has looked; the daemon's longest move is `daemon.move_timeout_s`, 30 s).
    #[arg(long, default_value_t = 30.0)]
    wait: f64,
}

pub(super) fn run(args: &GoalArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.wait.is_finite() && args.wait >= 0.0, "--wait must be >= 0 seconds");
    let sequence = args.sequence.unwrap_or_else(|| {
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_millis() as u64)
            .unwrap_or_default()
    });
    let request = if args.cancel {
        GoalRequest::cancel(sequence)
    } else {
        let (Some(x), Some(y)) = (args.x, args.y) else {
            anyhow::bail!("give --x and --y (metres), or --cancel");
        };
        let yaw = args.yaw.unwrap_or(0.0);
        anyhow::ensure!(
            [x, y, yaw].iter().all(|v| v.is_finite()),
            "--x, --y and --yaw must be finite numbers"
        );
        GoalRequest::go_to(
            sequence,
            &Pose2::new(x * 1e3, y * 1e3, yaw.to_radians()),
            args.yaw.is_some(),
        )
    };

    let prefix = args.prefix.as_deref();
    let (alive, inaccessible) = nodes_on_goal_service(prefix)?;
    if alive == 0 {
        let hint = if inaccessible > 0 {
            format!(
                "{inaccessible} process(es) of another user have it open: run this as the \
                 daemon's user (sudo -u dsloc dsloc goal ...; docs/systemd.md)"
            )
        } else {
            "is `dsloc run` running, with this --prefix (its --ipc-prefix or daemon.ipc_prefix)?"
                .to_string()
        };
        anyhow::bail!(
            "no process subscribes to {GOAL_SERVICE} under the prefix {}: the goal would be lost; {hint}",
            prefix.unwrap_or("iox2_")
        );
    }

    let ipc = Ipc::open(prefix)?;
    // Subscribe to the status first: every transition after the goal is sent is seen.
    let status = ipc.subscriber::<StatusReport>()?;
    let publisher = ipc.publisher::<GoalRequest>()?;
    publisher.publish(request)?;
    let what = if args.cancel {
        "cancel".to_string()
    } else {
        format!(
            "go to x {:.3} m, y {:.3} m{}",
            request.x_m,
            request.y_m,
            args.yaw.map(|d| format!(", yaw {d:.1}°")).unwrap_or_default()
        )
    };
    match taken(&ipc, &status, &request, Duration::from_secs_f64(args.wait))? {
        Taken::Yes(state) => {
            println!("goal {sequence}: {what}: taken by the daemon (state {})", state.name());
            // Other listeners (`dsloc echo goal`, loggers) look for it on their own schedule.
            let end = Instant::now() + LINGER;
            while Instant::now() < end && ipc.wait(Duration::from_millis(10)) {}
            Ok(())
        }
        Taken::Unconfirmed => {
            println!("goal {sequence}: {what}: sent");
            eprintln!(
                "dsloc: warning: the daemon made no transition within {} s: if it was idle it \
                 has the goal; if it was in a longer move the goal may be lost (see the \
                 daemon's log for \"goal {sequence}\")",
                args.wait
            );
            Ok(())
        }
        Taken::Interrupted => {
            anyhow::bail!("goal {sequence}: interrupted before the daemon took it; it may be lost")
        }
        Taken::Stopped => anyhow::bail!(
            "goal {sequence}: the daemon stopped before taking it (its state went to stopped)"
        ),
        Taken::Refused(why) => {
            anyhow::bail!("goal {sequence}: {what}: refused by the daemon: {why}")
        }
    }
}

/// What became of a goal just sent.
enum Taken {
    /// The daemon looked for goals (it entered this state).
    Yes(DaemonState),
    /// No sign either way within the wait.
    Unconfirmed,
    /// SIGINT / SIGTERM.
    Interrupted,
    /// The daemon stopped first.
    Stopped,
    /// The daemon refused it (its status note says why).
    Refused(String),
}

/// Watch the daemon's status until it has taken the goal (see the module's comment).
fn taken(
    ipc: &Ipc,
    status: &TopicSubscriber<StatusReport>,
    request: &GoalRequest,
    wait: Duration,
) -> anyhow::Result<Taken> {
    let mut end = Instant::now() + wait;
    let mut idle = false;
    while Instant::now() < end {
        if !ipc.wait(Duration::from_millis(5)) {
            return Ok(Taken::Interrupted);
        }
        while let Some(s) = status.try_receive()? {
            if let Some(why) = refusal_reason(s.detail(), request.sequence) {
                return Ok(Taken::Refused(why.to_string()));
            }
            match s.daemon_state() {
                Some(DaemonState::Capture) if shows(&s, request) => {
                    return Ok(Taken::Yes(DaemonState::Capture))
                }
                Some(DaemonState::Stopped) => return Ok(Taken::Stopped),
                // It polls for goals every 20 ms from now on.
                Some(DaemonState::Idle) if !idle => {
                    idle = true;
                    end = end.min(Instant::now() + Duration::from_millis(100));
                }
                _ => {}
            }
        }
    }
    Ok(if idle { Taken::Yes(DaemonState::Idle) } else { Taken::Unconfirmed })
}

/// Whether a `capture` status can follow the daemon's taking `request` (it takes the goals
/// right before; a status it sent just before looking would not show the request).
fn shows(s: &StatusReport, request: &GoalRequest) -> bool {
    if request.kind == GoalRequest::CANCEL {
        return s.has_goal == 0;
    }
    let ours = (s.goal[0] - request.x_m).abs() < 1e-9 && (s.goal[1] - request.y_m).abs() < 1e-9;
    s.has_goal == 1 && (ours || s.goals_queued > 0)
}

/// Nodes that have `dsloc/goal` open under `prefix`: (alive, of another user).
fn nodes_on_goal_service(prefix: Option<&str>) -> anyhow::Result<(usize, usize)> {
    // The same configuration as `dsloc::ipc` (iceoryx2's defaults, only the prefix changed).
    let mut config = Config::default();
    if let Some(p) = prefix {
        config.global.prefix = FileName::new(p.as_bytes())
            .map_err(|e| anyhow::anyhow!("iceoryx2 prefix {p:?}: {e:?}"))?;
    }
    let name: ServiceName = GOAL_SERVICE
        .try_into()
        .map_err(|e| anyhow::anyhow!("service name {GOAL_SERVICE}: {e:?}"))?;
    let details = ipc::Service::details(&name, &config, MessagingPattern::PublishSubscribe)
        .map_err(|e| anyhow::anyhow!("{e:?}"))
        .with_context(|| format!("looking up {GOAL_SERVICE}"))?;
    let nodes = details.and_then(|d| d.dynamic_details).map(|d| d.nodes).unwrap_or_default();
    let alive = nodes.iter().filter(|n| matches!(n, NodeState::Alive(_))).count();
    let inaccessible = nodes.iter().filter(|n| matches!(n, NodeState::Inaccessible(_))).count();
    Ok((alive, inaccessible))
}
