//! The mmap stream of an open device: waiting for fresh frames, and what its errors mean.

use std::io;
use std::time::Duration;

use v4l::buffer::{Flags as BufFlags, Type};
use v4l::io::traits::CaptureStream;
use v4l::prelude::MmapStream;
use v4l::{Device, Timestamp};

use super::config::{V4l2Config, MAX_CAPTURE_TIMEOUT_MS};
use super::negotiate::Negotiated;
use super::pixfmt::{bad_frame, to_gray};
use crate::clock;
use crate::error::{CameraError, GONE_ERRNOS};
use crate::frame::Stamp;
use crate::image::GrayImage;

/// poll(2) event "data to read": a filled buffer is waiting.
const POLLIN: i16 = 0x001;

pub(super) struct Session {
    pub device: Device,
    /// `None` after a failed capture left the stream's queue in an unknown state.
    pub stream: Option<Streaming>,
}

pub(super) struct Streaming {
    pub stream: MmapStream<'static>,
    pub started: bool,
}

/// How one capture attempt failed.
pub(super) enum Failure {
    /// The device went away; reopening may help.
    Gone(String),
    Other(CameraError),
}

pub(super) fn start_stream(
    device: &Device,
    config: &V4l2Config,
) -> io::Result<MmapStream<'static>> {
    let mut stream = MmapStream::with_buffers(device, Type::VideoCapture, config.buffers)?;
    stream.set_timeout(Duration::from_millis(
        config.capture_timeout_ms.clamp(1, MAX_CAPTURE_TIMEOUT_MS),
    ));
    Ok(stream)
}

/// Drop the frames already waiting, then wait for the next one. The outer error is an I/O
/// failure of the stream; the inner one a frame that arrived but cannot be used.
pub(super) fn grab(
    streaming: &mut Streaming,
    config: &V4l2Config,
    negotiated: Negotiated,
) -> io::Result<(u32, Stamp, Result<GrayImage, CameraError>)> {
    let stream = &mut streaming.stream;
    if streaming.started {
        for _ in 0..=config.buffers {
            if stream.handle().poll(POLLIN, 0)? == 0 {
                break;
            }
            CaptureStream::next(stream)?;
        }
    }
    streaming.started = true;
    let (buf, meta) = CaptureStream::next(stream)?;
    let device = config.path.as_str();
    let stamp = kernel_stamp(meta.flags, meta.timestamp).unwrap_or_else(clock::now);
    let used = (meta.bytesused as usize).min(buf.len());
    let image = if meta.flags.contains(BufFlags::ERROR) {
        Err(bad_frame(device, "the driver marked the buffer as corrupt"))
    } else if used == 0 {
        Err(bad_frame(device, "the driver returned an empty buffer"))
    } else {
        buf.get(..used)
            .ok_or_else(|| bad_frame(device, "buffer shorter than bytesused"))
            .and_then(|data| to_gray(device, negotiated.format, negotiated.layout, data))
    };
    Ok((meta.sequence, stamp, image))
}

/// The buffer's time, when the driver stamped it on CLOCK_MONOTONIC.
fn kernel_stamp(flags: BufFlags, time: Timestamp) -> Option<Stamp> {
    let monotonic =
        flags.bits() & BufFlags::TIMESTAMP_MASK.bits() == BufFlags::TIMESTAMP_MONOTONIC.bits();
    let time = Duration::from(time);
    if !monotonic || time.is_zero() {
        return None;
    }
    u64::try_from(time.as_nanos()).ok().map(Stamp)
}

pub(super) fn classify(config: &V4l2Config, e: io::Error) -> Failure {
    let device = config.path.clone();
    if e.kind() == io::ErrorKind::TimedOut {
        return Failure::Other(CameraError::Timeout {
            device,
            timeout_ms: config.capture_timeout_ms,
        });
    }
    if e.raw_os_error().is_some_and(|n| GONE_ERRNOS.contains(&n)) {
        return Failure::Gone(e.to_string());
    }
    Failure::Other(CameraError::from_io(device, e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn kernel_stamps_need_the_monotonic_flag_and_a_value() {
        let mono = BufFlags::TIMESTAMP_MONOTONIC;
        let t = Timestamp::new;
        assert_eq!(kernel_stamp(mono, t(2, 500)), Some(Stamp(2_000_500_000)));
        assert_eq!(
            kernel_stamp(mono | BufFlags::TSTAMP_SRC_SOE, t(2, 500)),
            Some(Stamp(2_000_500_000))
        );
        assert_eq!(kernel_stamp(mono, t(0, 0)), None);
        assert_eq!(kernel_stamp(BufFlags::TIMESTAMP_COPY, t(2, 0)), None);
        assert_eq!(kernel_stamp(mono, t(-1, 0)), None);
    }

    #[test]
    fn errors_are_classified() {
        let cfg = V4l2Config::with_path("/dev/video9");
        let timeout = io::Error::new(io::ErrorKind::TimedOut, "VIDIOC_DQBUF");
        assert!(matches!(
            classify(&cfg, timeout),
            Failure::Other(CameraError::Timeout { timeout_ms: 1000, .. })
        ));
        assert!(matches!(classify(&cfg, io::Error::from_raw_os_error(19)), Failure::Gone(_)));
        assert!(matches!(classify(&cfg, io::Error::from_raw_os_error(5)), Failure::Gone(_)));
        let busy = classify(&cfg, io::Error::from_raw_os_error(16));
        assert!(
            matches!(busy, Failure::Other(CameraError::Busy { ref device, .. }) if device == "/dev/video9")
        );
    }
}
