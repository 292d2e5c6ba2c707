//! One V4L2 capture device: open, negotiate, stream, capture, reopen after an unplug.

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::config::V4l2Config;
use super::negotiate::{negotiate, open_capture, resolve, Negotiated};
use super::pixfmt::{bad_frame, CaptureFormat, FrameLayout};
use super::stream::{classify, grab, start_stream, Failure, Session, Streaming};
use super::FrameSource;
use crate::error::{CameraError, ErrorKind};
use crate::frame::FrameMeta;
use crate::image::GrayImage;

/// A V4L2 capture device delivering 8-bit gray frames.
///
/// Every [`capture`](V4l2Camera::capture) returns a frame the driver completed after the
/// call began: frames that waited in the driver's queue meanwhile are dropped, since the
/// robot may have moved while they were taken.
pub struct V4l2Camera {
    config: V4l2Config,
    node: PathBuf,
    negotiated: Negotiated,
    /// `None` after the device went away and could not be reopened.
    session: Option<Session>,
    /// Added to the driver's sequence numbers, which restart with every stream.
    seq_base: u64,
    next_seq: u64,
}

impl fmt::Debug for V4l2Camera {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("V4l2Camera")
            .field("name", &self.config.path)
            .field("node", &self.node)
            .field("format", &self.negotiated.format)
            .field("layout", &self.negotiated.layout)
            .field("open", &self.session.is_some())
            .finish()
    }
}

impl V4l2Camera {
    /// Open the device, negotiate size and pixel format, start streaming and wait for the
    /// first frame (at most the capture timeout). Fails at once when there is no device.
    pub fn open(config: &V4l2Config) -> Result<Self, CameraError> {
        let problems = config.validate("");
        if !problems.is_empty() {
            return Err(CameraError::Unsupported {
                device: config.path.clone(),
                reason: format!("invalid configuration: {}", crate::problems::joined(&problems)),
            });
        }
        let (node, session, negotiated) = connect(config)?;
        let mut camera = V4l2Camera {
            config: config.clone(),
            node,
            negotiated,
            session: Some(session),
            seq_base: 0,
            next_seq: 0,
        };
        // The first frame proves the device streams; its content is not needed (UVC cameras
        // often send a corrupt first MJPG frame).
        match camera.capture_once() {
            Ok(_) => {}
            Err(Failure::Other(e)) if e.kind() == ErrorKind::BadData => {
                tracing::debug!(device = %camera.config.path, "first frame unusable: {e}");
            }
            Err(f) => return Err(camera.failure_error(f)),
        }
        tracing::info!(
            device = %camera.config.path,
            node = %camera.node.display(),
            "streaming {}x{} {}",
            camera.negotiated.layout.width,
            camera.negotiated.layout.height,
            camera.negotiated.format
        );
        Ok(camera)
    }

    /// The device as configured, for messages.
    pub fn name(&self) -> &str {
        &self.config.path
    }

    /// The device node the configured path resolved to.
    pub fn node(&self) -> &Path {
        &self.node
    }

    /// The configuration it was opened with.
    pub fn config(&self) -> &V4l2Config {
        &self.config
    }

    /// The pixel format the driver delivers.
    pub fn format(&self) -> CaptureFormat {
        self.negotiated.format
    }

    /// Size and row pitch of the frames.
    pub fn layout(&self) -> FrameLayout {
        self.negotiated.layout
    }

    /// The next frame, as gray, with the driver's sequence number and the buffer's kernel
    /// time (CLOCK_MONOTONIC; [`crate::clock::now`] when the driver gives none). After an unplug it
    /// reopens the device up to `reopen_attempts` times before returning `Disconnected`.
    pub fn capture(&mut self) -> Result<(FrameMeta, GrayImage), CameraError> {
        let mut reason = match self.capture_once() {
            Ok(frame) => return Ok(frame),
            Err(Failure::Other(e)) => return Err(e),
            Err(Failure::Gone(reason)) => reason,
        };
        tracing::warn!(device = %self.config.path, "camera lost: {reason}");
        for attempt in 1..=self.config.reopen_attempts {
            self.session = None; // close before reopening, or the new open finds it busy
            std::thread::sleep(
                Duration::from_millis(100 * u64::from(attempt)).min(Duration::from_secs(1)),
            );
            match self.reopen().map_err(Failure::Other).and_then(|()| self.capture_once()) {
                Ok(frame) => {
                    tracing::info!(device = %self.config.path, attempt, "camera reopened");
                    return Ok(frame);
                }
                Err(Failure::Gone(r)) => reason = r,
                Err(Failure::Other(e)) => reason = e.to_string(),
            }
            tracing::warn!(device = %self.config.path, attempt, "reopen failed: {reason}");
        }
        self.session = None;
        Err(CameraError::Disconnected {
            device: self.config.path.clone(),
            reason: format!("{reason} (after {} reopen attempts)", self.config.reopen_attempts),
        })
    }

    fn reopen(&mut self) -> Result<(), CameraError> {
        let (node, session, negotiated) = connect(&self.config)?;
        if negotiated != self.negotiated {
            tracing::warn!(device = %self.config.path, "reopened with {:?}, was {:?}", negotiated, self.negotiated);
        }
        self.node = node;
        self.negotiated = negotiated;
        self.session = Some(session);
        Ok(())
    }

    fn failure_error(&self, failure: Failure) -> CameraError {
        match failure {
            Failure::Gone(reason) => {
                CameraError::Disconnected { device: self.config.path.clone(), reason }
            }
            Failure::Other(e) => e,
        }
    }

    fn capture_once(&mut self) -> Result<(FrameMeta, GrayImage), Failure> {
        let name = self.config.path.as_str();
        let session = self
            .session
            .as_mut()
            .ok_or_else(|| Failure::Gone("closed after an earlier failure".into()))?;
        if session.stream.is_none() {
            let stream = start_stream(&session.device, &self.config)
                .map_err(|e| classify(&self.config, e))?;
            session.stream = Some(Streaming { stream, started: false });
            self.seq_base = self.next_seq;
        }
        let Some(streaming) = session.stream.as_mut() else {
            return Err(Failure::Other(bad_frame(name, "no stream")));
        };
        match grab(streaming, &self.config, self.negotiated) {
            Ok((driver_seq, stamp, image)) => {
                let seq = self.seq_base + u64::from(driver_seq);
                self.next_seq = seq + 1;
                Ok((FrameMeta { seq, stamp }, image.map_err(Failure::Other)?))
            }
            Err(e) => {
                // v4l's queue bookkeeping is off after a failed dequeue: restart the stream.
                session.stream = None;
                Err(classify(&self.config, e))
            }
        }
    }
}

impl FrameSource for V4l2Camera {
    fn name(&self) -> &str {
        V4l2Camera::name(self)
    }
    fn capture(&mut self) -> Result<(FrameMeta, GrayImage), CameraError> {
        V4l2Camera::capture(self)
    }
}

/// Resolve, open, check and negotiate; the stream's buffers are allocated but not started.
fn connect(config: &V4l2Config) -> Result<(PathBuf, Session, Negotiated), CameraError> {
    let name = config.path.as_str();
    let node = resolve(name)?;
    let device = open_capture(name, &node)?;
    let negotiated = negotiate(name, &device, config)?;
    let stream = start_stream(&device, config).map_err(|e| CameraError::from_io(name, e))?;
    Ok((node, Session { device, stream: Some(Streaming { stream, started: false }) }, negotiated))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn camera_is_send() {
        fn send<T: Send>() {}
        send::<V4l2Camera>();
    }
}
