//! Device errors. Each device kind has its own error enum; every variant names the device
//! (path or port) and maps to an [`ErrorKind`] that tells the caller what it can do about it.

use std::fmt;

/// What a caller can do about a device error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The device did not answer in time; retrying may help.
    Timeout,
    /// The device went away (unplugged, port closed); reopen it, with backoff.
    Disconnected,
    /// The device answered with data that cannot be used (corrupt frame, bad checksum).
    BadData,
    /// The device is busy with an earlier request; wait and retry.
    Busy,
    /// The device refused the request (out of range, wrong state); do not retry unchanged.
    Rejected,
    /// The device does not exist; check the configured path.
    NotFound,
    /// The device exists but this process may not open it; check groups and permissions.
    PermissionDenied,
    /// The device cannot do what the configuration asks (size, pixel format, baud rate).
    Unsupported,
    /// The host cut the request short (shutdown); not a device fault.
    Interrupted,
    /// Any other operating-system failure.
    Other,
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            ErrorKind::Timeout => "timeout",
            ErrorKind::Disconnected => "disconnected",
            ErrorKind::BadData => "bad data",
            ErrorKind::Busy => "busy",
            ErrorKind::Rejected => "rejected",
            ErrorKind::NotFound => "not found",
            ErrorKind::PermissionDenied => "permission denied",
            ErrorKind::Unsupported => "unsupported",
            ErrorKind::Interrupted => "interrupted",
            ErrorKind::Other => "other",
        };
        f.write_str(s)
    }
}

/// errno values meaning the device node is there but the device is gone (unplugged):
/// EIO, ENXIO, ENODEV, EPIPE, ESHUTDOWN.
pub const GONE_ERRNOS: [i32; 5] = [5, 6, 19, 32, 108];

impl ErrorKind {
    /// Map an operating-system error onto a kind.
    pub fn from_io(e: &std::io::Error) -> Self {
        use std::io::ErrorKind as K;
        match e.kind() {
            K::NotFound => ErrorKind::NotFound,
            K::PermissionDenied => ErrorKind::PermissionDenied,
            K::TimedOut | K::WouldBlock => ErrorKind::Timeout,
            K::BrokenPipe | K::ConnectionReset | K::ConnectionAborted | K::UnexpectedEof => {
                ErrorKind::Disconnected
            }
            K::InvalidData => ErrorKind::BadData,
            K::ResourceBusy => ErrorKind::Busy,
            K::Unsupported | K::InvalidInput => ErrorKind::Unsupported,
            _ => match e.raw_os_error() {
                Some(errno) if GONE_ERRNOS.contains(&errno) => ErrorKind::Disconnected,
                _ => ErrorKind::Other,
            },
        }
    }
}

/// Errors of the laser-line and stereo cameras.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CameraError {
    /// The device node does not exist or is not a capture device.
    #[error("camera {device}: not found: {reason}")]
    NotFound { device: String, reason: String },
    /// The device exists but this process may not open it.
    #[error("camera {device}: permission denied (is the user in group 'video'?)")]
    PermissionDenied { device: String },
    /// The device cannot deliver the requested size or pixel format.
    #[error("camera {device}: unsupported: {reason}")]
    Unsupported { device: String, reason: String },
    /// No frame arrived within the capture timeout.
    #[error("camera {device}: no frame within {timeout_ms} ms")]
    Timeout { device: String, timeout_ms: u64 },
    /// The device went away (unplugged); reopening may recover it.
    #[error("camera {device}: disconnected: {reason}")]
    Disconnected { device: String, reason: String },
    /// A frame arrived but cannot be used (truncated, corrupt MJPG, wrong size).
    #[error("camera {device}: bad frame: {reason}")]
    BadFrame { device: String, reason: String },
    /// The device is in use by another process or busy with an earlier request.
    #[error("camera {device}: busy: {reason}")]
    Busy { device: String, reason: String },
    /// Any other I/O failure.
    #[error("camera {device}: {source}")]
    Io {
        device: String,
        #[source]
        source: std::io::Error,
    },
}

impl CameraError {
    /// What the caller can do about it.
    pub fn kind(&self) -> ErrorKind {
        match self {
            CameraError::NotFound { .. } => ErrorKind::NotFound,
            CameraError::PermissionDenied { .. } => ErrorKind::PermissionDenied,
            CameraError::Unsupported { .. } => ErrorKind::Unsupported,
            CameraError::Timeout { .. } => ErrorKind::Timeout,
            CameraError::Disconnected { .. } => ErrorKind::Disconnected,
            CameraError::BadFrame { .. } => ErrorKind::BadData,
            CameraError::Busy { .. } => ErrorKind::Busy,
            CameraError::Io { source, .. } => ErrorKind::from_io(source),
        }
    }

    /// The device the error is about, as configured.
    pub fn device(&self) -> &str {
        match self {
            CameraError::NotFound { device, .. }
            | CameraError::PermissionDenied { device }
            | CameraError::Unsupported { device, .. }
            | CameraError::Timeout { device, .. }
            | CameraError::Disconnected { device, .. }
            | CameraError::BadFrame { device, .. }
            | CameraError::Busy { device, .. }
            | CameraError::Io { device, .. } => device,
        }
    }

    /// Classify an I/O error from `device` into the matching variant.
    pub fn from_io(device: impl Into<String>, source: std::io::Error) -> Self {
        let device = device.into();
        match ErrorKind::from_io(&source) {
            ErrorKind::NotFound => CameraError::NotFound { device, reason: source.to_string() },
            ErrorKind::PermissionDenied => CameraError::PermissionDenied { device },
            ErrorKind::Disconnected => {
                CameraError::Disconnected { device, reason: source.to_string() }
            }
            ErrorKind::Busy => CameraError::Busy { device, reason: source.to_string() },
            _ => CameraError::Io { device, source },
        }
    }
}

/// Errors of the wheel controller.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WheelError {
    /// The serial port does not exist.
    #[error("wheel controller {port}: not found: {reason}")]
    NotFound { port: String, reason: String },
    /// The port exists but this process may not open it.
    #[error("wheel controller {port}: permission denied (is the user in group 'dialout'?)")]
    PermissionDenied { port: String },
    /// No reply, or the move did not finish, within the timeout.
    #[error("wheel controller {port}: no {waiting_for} within {timeout_ms} ms")]
    Timeout { port: String, waiting_for: String, timeout_ms: u64 },
    /// The port went away or the controller stopped answering; reconnect with backoff.
    #[error("wheel controller {port}: disconnected: {reason}")]
    Disconnected { port: String, reason: String },
    /// A line from the controller broke the protocol (checksum, syntax, order, length).
    #[error("wheel controller {port}: protocol error: {reason}")]
    Protocol { port: String, reason: String },
    /// The controller is executing an earlier move.
    #[error("wheel controller {port}: busy")]
    Busy { port: String },
    /// The controller refused the command (out of range, stopped by its watchdog, ...).
    #[error("wheel controller {port}: rejected ({code}): {message}")]
    Rejected { port: String, code: String, message: String },
    /// The port cannot be configured as asked (baud rate, settings).
    #[error("wheel controller {port}: unsupported: {reason}")]
    Unsupported { port: String, reason: String },
    /// The host aborted the move (shutdown); the base was told to stop.
    #[error("wheel controller {port}: move aborted by the host; stop sent")]
    Interrupted { port: String },
    /// Any other I/O failure.
    #[error("wheel controller {port}: {source}")]
    Io {
        port: String,
        #[source]
        source: std::io::Error,
    },
}

impl WheelError {
    /// What the caller can do about it.
    pub fn kind(&self) -> ErrorKind {
        match self {
            WheelError::NotFound { .. } => ErrorKind::NotFound,
            WheelError::PermissionDenied { .. } => ErrorKind::PermissionDenied,
            WheelError::Timeout { .. } => ErrorKind::Timeout,
            WheelError::Disconnected { .. } => ErrorKind::Disconnected,
            WheelError::Protocol { .. } => ErrorKind::BadData,
            WheelError::Busy { .. } => ErrorKind::Busy,
            WheelError::Rejected { .. } => ErrorKind::Rejected,
            WheelError::Unsupported { .. } => ErrorKind::Unsupported,
            WheelError::Interrupted { .. } => ErrorKind::Interrupted,
            WheelError::Io { source, .. } => ErrorKind::from_io(source),
        }
    }

    /// The port the error is about, as configured.
    pub fn port(&self) -> &str {
        match self {
            WheelError::NotFound { port, .. }
            | WheelError::PermissionDenied { port }
            | WheelError::Timeout { port, .. }
            | WheelError::Disconnected { port, .. }
            | WheelError::Protocol { port, .. }
            | WheelError::Busy { port }
            | WheelError::Rejected { port, .. }
            | WheelError::Unsupported { port, .. }
            | WheelError::Interrupted { port }
            | WheelError::Io { port, .. } => port,
        }
    }
}
