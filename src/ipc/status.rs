//! `dsloc/status`: the daemon's state machine, published on every transition.

use super::{text, Topic, IPC_VERSION};
use iceoryx2::prelude::*;

/// The service's name.
pub const STATUS_SERVICE: &str = "dsloc/status";

/// Where the loop is. The numbers are the wire values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum DaemonState {
    /// Opening the devices and the services.
    Starting = 0,
    /// Capturing the laser frame and the stereo pair.
    Capture = 1,
    /// Running the laser and the vision paths and fusing them.
    Localize = 2,
    /// Updating the maps and publishing the pose.
    Publish = 3,
    /// Choosing the next move toward the goal.
    Plan = 4,
    /// The base executes a move.
    Move = 5,
    /// No goal: standing, waiting for one on `dsloc/goal`.
    Idle = 6,
    /// A device or the localization failed: standing, recovering (see the detail).
    Fault = 7,
    /// Shut down; the base is stopped.
    Stopped = 8,
}

impl DaemonState {
    /// The state of a wire value.
    pub fn from_wire(v: u32) -> Option<DaemonState> {
        use DaemonState::*;
        [Starting, Capture, Localize, Publish, Plan, Move, Idle, Fault, Stopped]
            .into_iter()
            .find(|s| *s as u32 == v)
    }

    pub fn name(self) -> &'static str {
        match self {
            DaemonState::Starting => "starting",
            DaemonState::Capture => "capture",
            DaemonState::Localize => "localize",
            DaemonState::Publish => "publish",
            DaemonState::Plan => "plan",
            DaemonState::Move => "move",
            DaemonState::Idle => "idle",
            DaemonState::Fault => "fault",
            DaemonState::Stopped => "stopped",
        }
    }
}

/// The daemon's status. `#[repr(C)]`; 176 bytes.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("dsloc_StatusReport_v2")]
pub struct StatusReport {
    /// [`IPC_VERSION`] of the sender.
    pub version: u32,
    /// A [`DaemonState`] wire value.
    pub state: u32,
    /// The step being worked on: capture, localize and publish give the step they localize;
    /// plan and move the step their move leads to (one more).
    pub step: u64,
    /// When the state was entered, CLOCK_MONOTONIC ns.
    pub stamp_ns: u64,
    /// Poses published so far.
    pub poses: u64,
    /// Faults met so far (device errors, failed localizations, refused moves).
    pub faults: u64,
    /// 1 while a goal is being pursued; then `goal` holds it (x, y m; yaw rad).
    pub has_goal: u32,
    /// Goals left after this one (route waypoints and received goals).
    pub goals_queued: u32,
    pub goal: [f64; 3],
    /// What the state is about: the fault, the refused move or goal; NUL-padded ASCII.
    pub detail: [u8; 96],
    /// Flags: bit 1 [`Self::SIMULATED`] (bit 0 is unused, as the pose's "not localized").
    pub flags: u32,
    pub _reserved: u32,
}

impl StatusReport {
    /// Flag: the devices are the simulator's, not a robot's.
    pub const SIMULATED: u32 = super::SIMULATED;

    /// The state, if the wire value is known.
    pub fn daemon_state(&self) -> Option<DaemonState> {
        DaemonState::from_wire(self.state)
    }

    /// The detail text.
    pub fn detail(&self) -> &str {
        text::read(&self.detail)
    }

    /// A report in `state` with `detail`; the counters are the caller's.
    pub fn new(state: DaemonState, step: u64, stamp_ns: u64, detail: &str) -> StatusReport {
        StatusReport {
            version: IPC_VERSION,
            state: state as u32,
            step,
            stamp_ns,
            poses: 0,
            faults: 0,
            has_goal: 0,
            goals_queued: 0,
            goal: [0.0; 3],
            detail: text::fixed(detail),
            flags: 0,
            _reserved: 0,
        }
    }
}

impl Topic for StatusReport {
    const SERVICE: &'static str = STATUS_SERVICE;
}
