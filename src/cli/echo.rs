//! `dsloc echo pose`: print the poses published on `dsloc/pose`, one line each.

use crate::ipc::PoseSubscriber;
use std::time::{Duration, Instant};

#[derive(Debug, clap::Args)]
pub(super) struct EchoArgs {
    /// iceoryx2 prefix of the shared-memory resources (the daemon's `--ipc-prefix`).
    #[arg(long)]
    prefix: Option<String>,
    /// Stop after this many poses (default: run until interrupted).
    #[arg(long)]
    count: Option<u64>,
    /// Give up after this many seconds without reaching `--count` (exit status 1).
    #[arg(long)]
    timeout: Option<f64>,
}

pub(super) fn pose(args: &EchoArgs) -> anyhow::Result<()> {
    let subscriber = PoseSubscriber::create(args.prefix.as_deref())?;
    let deadline = args.timeout.map(|s| Instant::now() + Duration::from_secs_f64(s.max(0.0)));
    let mut received = 0u64;
    while subscriber.wait(Duration::from_millis(10)) {
        while let Some(p) = subscriber.try_receive()? {
            println!(
                "seq {} stamp_ns {} frame {} x {:.4} y {:.4} yaw {:.5} flags {} sd_x {:.5} sd_yaw {:.6}",
                p.sequence,
                p.stamp_ns,
                p.frame(),
                p.x_m,
                p.y_m,
                p.yaw_rad,
                p.flags,
                p.covariance[0].sqrt(),
                p.covariance[8].sqrt()
            );
            received += 1;
            if args.count.is_some_and(|n| received >= n) {
                return Ok(());
            }
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            anyhow::bail!("{received} poses received before the {:?} s timeout", args.timeout);
        }
    }
    Ok(())
}
