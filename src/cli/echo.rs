//! `dsloc echo pose|step|status|goal`: print what is published on a dsloc service, one line per
//! sample (docs/ipc.md describes the services and the lines).
//!
//! The subscriber sees only what is published after it connected (the services keep no
//! history). Resources are owner-only: run it as the daemon's user (docs/systemd.md).

use crate::ipc::{
    GoalRequest, Ipc, PoseStamped, SensorReport, StatusReport, StepReport, Topic, SIMULATED,
};
use std::time::{Duration, Instant};

#[derive(Debug, clap::Args)]
pub(super) struct EchoArgs {
    /// iceoryx2 prefix of the shared-memory resources (the daemon's `--ipc-prefix`).
    #[arg(long)]
    prefix: Option<String>,
    /// Stop after this many samples (default: run until interrupted).
    #[arg(long)]
    count: Option<u64>,
    /// Give up after this many seconds without reaching `--count` (exit status 1).
    #[arg(long)]
    timeout: Option<f64>,
}

/// `dsloc echo pose`: the fused poses.
pub(super) fn pose(args: &EchoArgs) -> anyhow::Result<()> {
    echo::<PoseStamped>(args, "poses", pose_line)
}

/// `dsloc echo step`: the step reports.
pub(super) fn step(args: &EchoArgs) -> anyhow::Result<()> {
    echo::<StepReport>(args, "step reports", step_line)
}

/// `dsloc echo status`: the daemon's state transitions.
pub(super) fn status(args: &EchoArgs) -> anyhow::Result<()> {
    echo::<StatusReport>(args, "status reports", status_line)
}

/// `dsloc echo goal`: the goal requests sent to the daemon (by `dsloc goal` or others).
pub(super) fn goal(args: &EchoArgs) -> anyhow::Result<()> {
    echo::<GoalRequest>(args, "goal requests", goal_line)
}

/// Subscribe to `T`'s service and print `line(sample)` for each sample until `--count`, the
/// timeout (an error) or SIGINT / SIGTERM (success).
fn echo<T: Topic>(args: &EchoArgs, what: &str, line: fn(&T) -> String) -> anyhow::Result<()> {
    let ipc = Ipc::open(args.prefix.as_deref())?;
    let subscriber = ipc.subscriber::<T>()?;
    tracing::debug!(
        "subscribed to {} under the prefix {}",
        T::SERVICE,
        args.prefix.as_deref().unwrap_or("iox2_")
    );
    let deadline = args.timeout.map(|s| Instant::now() + Duration::from_secs_f64(s.max(0.0)));
    let mut received = 0u64;
    if args.count == Some(0) {
        return Ok(());
    }
    while ipc.wait(Duration::from_millis(10)) {
        while let Some(sample) = subscriber.try_receive()? {
            println!("{}", line(&sample));
            received += 1;
            if args.count.is_some_and(|n| received >= n) {
                return Ok(());
            }
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            anyhow::bail!(
                "{received} {what} received on {} before the {} s timeout",
                T::SERVICE,
                args.timeout.unwrap_or_default()
            );
        }
    }
    Ok(())
}

/// `sim` when `flags` has the simulated bit (a simulated run), else `robot`.
fn source(flags: u32) -> &'static str {
    if flags & SIMULATED != 0 {
        "sim"
    } else {
        "robot"
    }
}

/// `seq N stamp_ns N frame F x M y M yaw RAD flags N source sim|robot sd_x M sd_yaw RAD
/// version N`
fn pose_line(p: &PoseStamped) -> String {
    format!(
        "seq {} stamp_ns {} frame {} x {:.4} y {:.4} yaw {:.5} flags {} source {} sd_x {:.5} sd_yaw {:.6} version {}",
        p.sequence,
        p.stamp_ns,
        p.frame(),
        p.x_m,
        p.y_m,
        p.yaw_rad,
        p.flags,
        source(p.flags),
        p.covariance[0].sqrt(),
        p.covariance[8].sqrt(),
        p.version,
    )
}

/// One sensor: `ok x M y M yaw RAD U U support N time_ms T`, or `failed "WHY" U U time_ms T`
/// (a gated estimate is shown with its values and its `failure` text).
fn sensor_cell(s: &SensorReport) -> String {
    let failure = s.failure();
    let why = if failure.is_empty() { String::new() } else { format!(" failure {failure:?}") };
    if s.valid == 1 {
        format!(
            "ok x {:.4} y {:.4} yaw {:.5} U {:.3} support {} time_ms {:.1}{why}",
            s.x_m, s.y_m, s.yaw_rad, s.uncertainty, s.support, s.time_ms
        )
    } else {
        format!("failed U {:.3} time_ms {:.1}{why}", s.uncertainty, s.time_ms)
    }
}

/// `step N flags F source S move KIND VALUE odometry X Y YAW | laser ... | vision ... | fused ... |
/// K TZ TH m(Θ) TZ TH | capture_ms .. localize_ms .. capture_to_publish_ms .. version N`
fn step_line(r: &StepReport) -> String {
    let mv = match r.move_kind {
        0 => "none".to_string(),
        1 => format!("translate {:.4}", r.move_value),
        2 => format!("rotate {:.5}", r.move_value),
        k => format!("kind{k} {}", r.move_value),
    };
    let fused = if r.flags & StepReport::NOT_LOCALIZED == 0 {
        format!("x {:.4} y {:.4} yaw {:.5}", r.fused[0], r.fused[1], r.fused[2])
    } else {
        "none".to_string()
    };
    format!(
        "step {} flags {} source {} move {mv} odometry {:.4} {:.4} {:.5} | laser {} | vision {} | fused {fused} | K {:.4} {:.4} m(Θ) {:.4} {:.4} | capture_ms {:.1} localize_ms {:.1} capture_to_publish_ms {:.1} version {}",
        r.step,
        r.flags,
        source(r.flags),
        r.odometry[0],
        r.odometry[1],
        r.odometry[2],
        sensor_cell(&r.laser),
        sensor_cell(&r.vision),
        r.conflict[0],
        r.conflict[1],
        r.frame_mass[0],
        r.frame_mass[1],
        r.capture_ms,
        r.localize_ms,
        r.capture_to_publish_ms,
        r.version,
    )
}

/// `state NAME source S step N poses N faults N goal (none | x M y M yaw RAD) queued N stamp_ns N
/// version N detail "TEXT"`
fn status_line(s: &StatusReport) -> String {
    let state = match s.daemon_state() {
        Some(state) => state.name().to_string(),
        None => format!("unknown({})", s.state),
    };
    let goal = if s.has_goal == 1 {
        format!("x {:.4} y {:.4} yaw {:.5}", s.goal[0], s.goal[1], s.goal[2])
    } else {
        "none".to_string()
    };
    format!(
        "state {state} source {} step {} poses {} faults {} goal {goal} queued {} stamp_ns {} version {} detail {:?}",
        source(s.flags),
        s.step,
        s.poses,
        s.faults,
        s.goals_queued,
        s.stamp_ns,
        s.version,
        s.detail(),
    )
}

/// `goal N go_to x M y M [yaw RAD] version N` or `goal N cancel version N`
fn goal_line(g: &GoalRequest) -> String {
    let what = match g.kind {
        GoalRequest::GO_TO if g.use_yaw == 1 => {
            format!("go_to x {:.4} y {:.4} yaw {:.5}", g.x_m, g.y_m, g.yaw_rad)
        }
        GoalRequest::GO_TO => format!("go_to x {:.4} y {:.4}", g.x_m, g.y_m),
        GoalRequest::CANCEL => "cancel".to_string(),
        k => format!("kind{k}"),
    };
    format!("goal {} {what} version {}", g.sequence, g.version)
}
