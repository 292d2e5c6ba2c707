//! Receive the daemon's poses from another Rust process.
//!
//! ```sh
//! cargo run --release --example pose_subscriber -- [PREFIX] [COUNT]
//! ```
//!
//! PREFIX is the daemon's iceoryx2 prefix (`dsloc run --ipc-prefix`, or `daemon.ipc_prefix`;
//! leave it out for iceoryx2's default `iox2_`); COUNT stops after that many poses (default:
//! until Ctrl-C). Start it before or while the daemon runs: the pose service keeps no history,
//! so a subscriber gets the poses published after it exists. The shared memory belongs to the
//! daemon's user only, so run this as that user (docs/systemd.md).

use dsloc::ipc::{Ipc, PoseStamped, IPC_VERSION};
use std::time::Duration;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let prefix = args.next().filter(|p| !p.is_empty());
    let count: Option<u64> = args.next().map(|c| c.parse()).transpose()?;

    // One iceoryx2 node per process, under the prefix. `Ipc::open` lets SIGINT and SIGTERM
    // end `wait` (so Ctrl-C stops the loop below cleanly).
    let ipc = Ipc::open(prefix.as_deref())?;
    // A subscriber on `dsloc/pose`: the service and its type (`PoseStamped`, iceoryx2 type name
    // `dsloc_PoseStamped_v1`) come from the `Topic` the type implements. The service is created
    // if the daemon has not started yet; it opens the same one.
    let poses = ipc.subscriber::<PoseStamped>()?;
    eprintln!("listening on dsloc/pose (prefix {})", prefix.as_deref().unwrap_or("iox2_"));

    let mut received = 0u64;
    // Sleep up to 10 ms at a time; false once a termination signal arrived.
    while ipc.wait(Duration::from_millis(10)) {
        // Take every pose that has arrived; each is copied out of shared memory.
        while let Some(p) = poses.try_receive()? {
            if p.version != IPC_VERSION {
                eprintln!(
                    "pose {}: IPC version {} (expected {IPC_VERSION})",
                    p.sequence, p.version
                );
                continue;
            }
            // REP-103 at this boundary: metres and radians in the `map` frame.
            let localized = p.flags & PoseStamped::NOT_LOCALIZED == 0;
            let simulated = p.flags & PoseStamped::SIMULATED != 0;
            println!(
                "seq {} frame {} x {:.4} m y {:.4} m yaw {:.2}° sd_x {:.1} mm{}{}",
                p.sequence,
                p.frame(),
                p.x_m,
                p.y_m,
                p.yaw_rad.to_degrees(),
                p.covariance[0].max(0.0).sqrt() * 1e3,
                if localized { "" } else { " (not localized: dead reckoning)" },
                if simulated { " (simulated robot)" } else { "" }
            );
            received += 1;
            if count.is_some_and(|n| received >= n) {
                return Ok(());
            }
        }
    }
    Ok(())
}
