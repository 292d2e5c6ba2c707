#!/usr/bin/env python3
"""Receive dsloc's poses (``dsloc/pose``) with the iceoryx2 Python package and print them.

    pip install iceoryx2==0.10.0        # or: make pyvenv (target/pyvenv)
    python3 examples/python/pose_subscriber.py [--prefix P] [--count N] [--timeout S]

One line per pose, like ``dsloc echo pose``:
``seq N stamp_ns N frame map x M y M yaw RAD flags F source sim|robot sd_x M sd_yaw RAD
version V`` (``source sim``: the pose comes from a simulated run, flag bit 1).
Exit status 0 after ``--count`` poses (or on SIGINT / SIGTERM), 1 on ``--timeout``.

The service keeps no history: only poses published after the subscriber exists arrive. The
shared memory is owner-only: run this as the daemon's user (docs/systemd.md).
"""

import argparse
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import dsloc_ipc  # noqa: E402  (ctypes only)

try:
    import iceoryx2 as iox2
except ImportError as e:  # pragma: no cover - depends on the environment
    sys.exit(
        f"pose_subscriber: the iceoryx2 package is missing ({e}): "
        "pip install iceoryx2==0.10.0, or run `make pyvenv` and use target/pyvenv/bin/python"
    )


def source(flags: int) -> str:
    """``sim`` when the simulated flag is set, else ``robot``."""
    return "sim" if flags & dsloc_ipc.SIMULATED else "robot"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prefix", help="iceoryx2 prefix (the daemon's --ipc-prefix)")
    parser.add_argument("--count", type=int, help="stop after this many poses")
    parser.add_argument("--timeout", type=float, help="give up after this many seconds")
    args = parser.parse_args()

    # iceoryx2's default configuration with only the prefix changed, as the daemon does
    # (Rust: Config::default(), global.prefix). iox2.NodeBuilder.new() without .config()
    # would use iox2.config.global_config(), which may read an iceoryx2.toml.
    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    node = dsloc_ipc.open_node(args.prefix)
    # The settings must be the daemon's: if this process creates the service first, the daemon
    # opens it afterwards and checks them.
    service = dsloc_ipc.open_service(node, dsloc_ipc.PoseStamped)
    subscriber = service.subscriber_builder().buffer_size(dsloc_ipc.SUBSCRIBER_BUFFER).create()
    print(f"pose_subscriber: subscribed to {dsloc_ipc.PoseStamped.SERVICE} under the prefix "
          f"{args.prefix or 'iox2_'}", file=sys.stderr, flush=True)

    deadline = None if args.timeout is None else time.monotonic() + args.timeout
    received = 0
    if args.count == 0:
        return 0
    try:
        while True:
            node.wait(iox2.Duration.from_millis(10))
            while True:
                sample = subscriber.receive()
                if sample is None:
                    break
                # Copy the pose out of shared memory and give the sample back at once.
                pose = dsloc_ipc.PoseStamped.from_buffer_copy(sample.payload().contents)
                sample.delete()
                print(
                    f"seq {pose.sequence} stamp_ns {pose.stamp_ns} frame {pose.frame()} "
                    f"x {pose.x_m:.4f} y {pose.y_m:.4f} yaw {pose.yaw_rad:.5f} "
                    f"flags {pose.flags} source {source(pose.flags)} sd_x {math.sqrt(max(pose.covariance[0], 0.0)):.5f} "
                    f"sd_yaw {math.sqrt(max(pose.covariance[8], 0.0)):.6f} "
                    f"version {pose.version}",
                    flush=True,
                )
                received += 1
                if args.count is not None and received >= args.count:
                    return 0
            if deadline is not None and time.monotonic() >= deadline:
                print(f"pose_subscriber: {received} poses received before the "
                      f"{args.timeout} s timeout", file=sys.stderr)
                return 1
    except iox2.NodeWaitFailure:  # SIGINT / SIGTERM
        return 0


if __name__ == "__main__":
    sys.exit(main())
