"""ctypes mirrors of dsloc's shared-memory types (src/ipc/*.rs), for the iceoryx2 Python package.

Every class has the field order and types of its Rust ``#[repr(C)]`` struct, so that ctypes
lays it out the same way (natural alignment, as ``repr(C)``), and a ``type_name()`` classmethod
returning the Rust ``#[type_name(...)]`` string: iceoryx2 compares the type name, the size and
the alignment when a port opens a service, and refuses a mismatch. docs/ipc.md has the field
tables; tests/integration/ipc_layout.rs checks these classes against the Rust types (sizes, offsets, names).

Units at this boundary follow ROS REP-103: metres and radians, x forward, y left, yaw
counter-clockwise, in the ``map`` frame (the start pose is the origin).

Only ``ctypes`` is needed to import this module; ``open_node`` and ``open_service`` need the
``iceoryx2`` package (``pip install iceoryx2==0.10.0``, or ``make pyvenv``).
"""

import ctypes

#: Version of the IPC types (``dsloc::ipc::IPC_VERSION``); every sample's ``version`` field.
IPC_VERSION = 2

#: ``flags`` bit 1 of PoseStamped, StepReport and StatusReport: the devices are the simulator's
#: (``devices.backend = "sim"``), so the poses are not a robot's.
SIMULATED = 2

#: Service settings of ``dsloc::ipc`` (src/ipc/port.rs): a port that creates a service must
#: create it with these, or the daemon cannot open it afterwards.
MAX_PUBLISHERS = 4
MAX_SUBSCRIBERS = 16
SUBSCRIBER_BUFFER = 16


def _text(field) -> str:
    """The text of a NUL-padded ASCII field (up to its first NUL)."""
    raw = bytes(field)
    return raw.split(b"\0", 1)[0].decode("ascii", errors="replace")


def _fixed(text: str, size: int):
    """``text`` as a NUL-padded ASCII field of ``size`` bytes (cut to leave one NUL)."""
    data = text.encode("ascii", errors="replace")[: size - 1]
    return (ctypes.c_uint8 * size)(*data)


class PoseStamped(ctypes.Structure):
    """``dsloc/pose``: the fused pose in the map frame, with its covariance. 136 bytes."""

    SERVICE = "dsloc/pose"
    SIZE = 136
    #: ``flags`` bit 0: the step's localization failed; the pose is dead reckoning.
    NOT_LOCALIZED = 1
    #: ``flags`` bit 1: a simulated run.
    SIMULATED = SIMULATED

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("sequence", ctypes.c_uint64),
        ("stamp_ns", ctypes.c_uint64),  # capture time, CLOCK_MONOTONIC ns
        ("frame_id", ctypes.c_uint8 * 16),  # NUL-padded ASCII, "map"
        ("x_m", ctypes.c_double),
        ("y_m", ctypes.c_double),
        ("yaw_rad", ctypes.c_double),
        ("covariance", ctypes.c_double * 9),  # (x, y, yaw) row-major, m² and rad²
    ]

    @classmethod
    def type_name(cls) -> str:
        return "dsloc_PoseStamped_v1"

    def frame(self) -> str:
        return _text(self.frame_id)


class SensorReport(ctypes.Structure):
    """One sensor's estimate of the last move (robot frame at the move's start). 112 bytes."""

    SIZE = 112

    _fields_ = [
        ("valid", ctypes.c_uint32),  # 1: estimate given; 0: failed (see failure)
        ("support", ctypes.c_uint32),  # TrICP: points kept; SIFT: inlier matches
        ("x_m", ctypes.c_double),
        ("y_m", ctypes.c_double),
        ("yaw_rad", ctypes.c_double),
        ("uncertainty", ctypes.c_double),  # U in [0, 1]
        ("time_ms", ctypes.c_double),
        ("failure", ctypes.c_uint8 * 64),  # NUL-padded ASCII, empty when valid
    ]

    @classmethod
    def type_name(cls) -> str:
        return "dsloc_SensorReport_v1"

    def failure_text(self) -> str:
        return _text(self.failure)


class StepReport(ctypes.Structure):
    """``dsloc/step``: one localization step. 368 bytes."""

    SERVICE = "dsloc/step"
    SIZE = 368
    NOT_LOCALIZED = 1
    SIMULATED = SIMULATED
    MOVE_NONE, MOVE_TRANSLATE, MOVE_ROTATE = 0, 1, 2

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),  # bit 0: not localized, bit 1: simulated
        ("step", ctypes.c_uint64),
        ("stamp_ns", ctypes.c_uint64),
        ("move_kind", ctypes.c_uint32),  # 0 none, 1 translate (m), 2 rotate (rad)
        ("_reserved", ctypes.c_uint32),
        ("move_value", ctypes.c_double),
        ("odometry", ctypes.c_double * 3),  # x, y m; yaw rad
        ("laser", SensorReport),
        ("vision", SensorReport),
        ("fused", ctypes.c_double * 3),  # x, y m; yaw rad; zeros when not localized
        ("conflict", ctypes.c_double * 2),  # Dempster's K on the Tz and θ lines
        ("frame_mass", ctypes.c_double * 2),  # m(Θ) on the Tz and θ lines
        ("capture_ms", ctypes.c_double),
        ("localize_ms", ctypes.c_double),
        ("capture_to_publish_ms", ctypes.c_double),
    ]

    @classmethod
    def type_name(cls) -> str:
        return "dsloc_StepReport_v1"


#: ``StatusReport.state`` wire values (``dsloc::ipc::DaemonState``).
DAEMON_STATES = (
    "starting",
    "capture",
    "localize",
    "publish",
    "plan",
    "move",
    "idle",
    "fault",
    "stopped",
)


class StatusReport(ctypes.Structure):
    """``dsloc/status``: the daemon's state, published on every transition. 176 bytes."""

    SERVICE = "dsloc/status"
    SIZE = 176
    #: ``flags`` bit 1: a simulated run.
    SIMULATED = SIMULATED

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("state", ctypes.c_uint32),  # index into DAEMON_STATES
        ("step", ctypes.c_uint64),
        ("stamp_ns", ctypes.c_uint64),
        ("poses", ctypes.c_uint64),
        ("faults", ctypes.c_uint64),
        ("has_goal", ctypes.c_uint32),
        ("goals_queued", ctypes.c_uint32),
        ("goal", ctypes.c_double * 3),  # x, y m; yaw rad (when has_goal)
        ("detail", ctypes.c_uint8 * 96),  # NUL-padded ASCII
        ("flags", ctypes.c_uint32),  # bit 1: simulated
        ("_reserved", ctypes.c_uint32),
    ]

    @classmethod
    def type_name(cls) -> str:
        return "dsloc_StatusReport_v2"

    def state_name(self) -> str:
        if self.state < len(DAEMON_STATES):
            return DAEMON_STATES[self.state]
        return f"unknown({self.state})"

    def detail_text(self) -> str:
        return _text(self.detail)


class GoalRequest(ctypes.Structure):
    """``dsloc/goal`` (the daemon subscribes): where to send the robot. 48 bytes."""

    SERVICE = "dsloc/goal"
    SIZE = 48
    GO_TO = 0
    CANCEL = 1

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),  # GO_TO or CANCEL
        ("sequence", ctypes.c_uint64),  # the sender's count, in the daemon's log
        ("x_m", ctypes.c_double),
        ("y_m", ctypes.c_double),
        ("yaw_rad", ctypes.c_double),
        ("use_yaw", ctypes.c_uint32),  # 1: turn to yaw_rad at the goal
        ("_reserved", ctypes.c_uint32),
    ]

    @classmethod
    def type_name(cls) -> str:
        return "dsloc_GoalRequest_v1"

    @classmethod
    def go_to(cls, sequence, x_m, y_m, yaw_rad=None):
        return cls(
            IPC_VERSION,
            cls.GO_TO,
            sequence,
            x_m,
            y_m,
            0.0 if yaw_rad is None else yaw_rad,
            0 if yaw_rad is None else 1,
            0,
        )

    @classmethod
    def cancel(cls, sequence):
        return cls(IPC_VERSION, cls.CANCEL, sequence, 0.0, 0.0, 0.0, 0, 0)


class FrameHeader(ctypes.Structure):
    """User header of ``dsloc/frame/laser`` and ``dsloc/frame/stereo`` (payload: ``[u8]``,
    ``images`` gray images of ``width`` × ``height`` one after the other). 40 bytes."""

    SIZE = 40

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("images", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("stamp_ns", ctypes.c_uint64),
        ("second_stamp_ns", ctypes.c_uint64),
        ("width", ctypes.c_uint32),
        ("height", ctypes.c_uint32),
    ]

    @classmethod
    def type_name(cls) -> str:
        return "dsloc_FrameHeader_v1"


#: Every mirrored type.
TYPES = (PoseStamped, SensorReport, StepReport, StatusReport, GoalRequest, FrameHeader)

# The documented sizes (the Rust doc comments, docs/ipc.md) must be what ctypes lays out.
for _t in TYPES:
    if ctypes.sizeof(_t) != _t.SIZE or ctypes.alignment(_t) != 8:
        raise ImportError(
            f"dsloc_ipc: {_t.__name__} is {ctypes.sizeof(_t)} bytes aligned to "
            f"{ctypes.alignment(_t)}, expected {_t.SIZE} aligned to 8"
        )


def config(prefix=None):
    """iceoryx2's configuration as dsloc uses it: the built-in defaults (no iceoryx2.toml is
    read, like Rust's ``Config::default()``) with only ``global.prefix`` changed."""
    import iceoryx2 as iox2

    cfg = iox2.config.default()
    if prefix:
        cfg.global_cfg.prefix = iox2.FileName.new(prefix)
    return cfg


def open_node(prefix=None):
    """A node under ``prefix`` (``None``: iceoryx2's default, ``iox2_``); SIGINT and SIGTERM
    make ``node.wait()`` raise ``iceoryx2.NodeWaitFailure``."""
    import iceoryx2 as iox2

    return (
        iox2.NodeBuilder.new()
        .config(config(prefix))
        .signal_handling_mode(iox2.SignalHandlingMode.HandleTerminationRequests)
        .create(iox2.ServiceType.Ipc)
    )


def open_service(node, payload_type):
    """Open (or create) the publish-subscribe service of ``payload_type`` (a class above with a
    ``SERVICE``) with dsloc's settings."""
    import iceoryx2 as iox2

    return (
        node.service_builder(iox2.ServiceName.new(payload_type.SERVICE))
        .publish_subscribe(payload_type)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
        .enable_safe_overflow(True)
        .open_or_create()
    )


def layout():
    """Every type's name, size, alignment and field offsets (tests/integration/ipc_layout.rs compares them
    with the Rust types)."""

    def fields(t, base=""):
        out = {}
        for name, ftype in t._fields_:
            offset = getattr(t, name).offset
            out[base + name] = offset
            if isinstance(ftype, type) and issubclass(ftype, ctypes.Structure):
                for sub, off in fields(ftype, base + name + ".").items():
                    out[sub] = offset + off
        return out

    return {
        t.__name__: {
            "type_name": t.type_name(),
            "size": ctypes.sizeof(t),
            "align": ctypes.alignment(t),
            "fields": fields(t),
        }
        for t in TYPES
    }


if __name__ == "__main__":
    import json

    print(json.dumps(layout(), indent=1, sort_keys=True))
