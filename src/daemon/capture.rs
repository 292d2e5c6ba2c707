//! Capture threads: one per camera. On request each captures (retrying a failed capture),
//! publishes the frame on its iceoryx2 frame service, and answers with the frame's sequence
//! number or the error. The loop then takes the frame from the service like any subscriber.

use crate::ipc::{
    FramePublisher, FrameSubscriber, Ipc, IpcError, LASER_FRAME_SERVICE, STEREO_FRAME_SERVICE,
};
use crate::localize::FrameError;
use crossbeam_channel::{bounded, Receiver, RecvTimeoutError, Sender};
use dsloc_hal::{ErrorKind, LaserFrame, LaserLineCamera, StereoCamera, StereoFrame};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A camera as a capture thread drives it.
pub(super) enum Camera {
    Laser(Box<dyn LaserLineCamera>),
    Stereo(Box<dyn StereoCamera>),
}

impl Camera {
    fn name(&self) -> String {
        match self {
            Camera::Laser(c) => c.name().to_string(),
            Camera::Stereo(c) => c.name().to_string(),
        }
    }

    fn service(&self) -> &'static str {
        match self {
            Camera::Laser(_) => LASER_FRAME_SERVICE,
            Camera::Stereo(_) => STEREO_FRAME_SERVICE,
        }
    }

    /// Capture and publish; the frame's sequence number.
    fn capture_into(&mut self, publisher: &FramePublisher) -> Result<u64, FrameError> {
        let published = match self {
            Camera::Laser(c) => {
                let frame = c.capture()?;
                publisher.publish_laser(&frame).map(|()| frame.meta.seq)
            }
            Camera::Stereo(c) => {
                let frame = c.capture()?;
                publisher.publish_stereo(&frame).map(|()| frame.meta.seq)
            }
        };
        published.map_err(|e| self.transfer(format!("publishing the frame: {e}")))
    }

    fn transfer(&self, reason: String) -> FrameError {
        FrameError::Transfer { camera: self.name(), reason }
    }
}

/// The answer to one request.
struct Reply {
    request: u64,
    result: Result<u64, FrameError>,
}

/// A running capture thread and the loop's subscriber to its frames.
pub(super) struct CaptureThread {
    name: String,
    requests: Option<Sender<u64>>,
    replies: Receiver<Reply>,
    frames: FrameSubscriber,
    handle: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for CaptureThread {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CaptureThread({})", self.name)
    }
}

/// Why the capture threads could not start.
#[derive(Debug, thiserror::Error)]
pub enum CaptureStartError {
    /// The frame service could not be opened.
    #[error("camera {camera}: {source}")]
    Ipc {
        camera: String,
        #[source]
        source: IpcError,
    },
    /// The thread could not be spawned, or died while starting.
    #[error("camera {camera}: capture thread: {reason}")]
    Thread { camera: String, reason: String },
}

impl CaptureThread {
    /// Start the thread for `camera`, publishing frames of up to `width` × `height` under the
    /// iceoryx2 `prefix`; `retries` failed captures are retried per request.
    pub(super) fn spawn(
        camera: Camera,
        ipc: &Ipc,
        prefix: Option<String>,
        (width, height): (u32, u32),
        retries: u32,
    ) -> Result<CaptureThread, CaptureStartError> {
        let name = camera.name();
        let service = camera.service();
        let (req_tx, req_rx) = bounded::<u64>(4);
        let (rep_tx, rep_rx) = bounded::<Reply>(4);
        let (ready_tx, ready_rx) = bounded::<Result<(), IpcError>>(1);
        let thread_name = format!("capture {name}");
        let handle = std::thread::Builder::new()
            .name(thread_name)
            .spawn(move || {
                // iceoryx2 ports stay on the thread that made them.
                let publisher = Ipc::open_without_signals(prefix.as_deref()).and_then(|ipc| {
                    FramePublisher::create(&ipc, service, width, height).map(|p| (ipc, p))
                });
                let (_ipc, publisher) = match publisher {
                    Ok(p) => {
                        let _ = ready_tx.send(Ok(()));
                        p
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                serve(camera, &publisher, &req_rx, &rep_tx, retries);
            })
            .map_err(|e| CaptureStartError::Thread {
                camera: name.clone(),
                reason: e.to_string(),
            })?;
        match ready_rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(source)) => return Err(CaptureStartError::Ipc { camera: name, source }),
            Err(_) => {
                return Err(CaptureStartError::Thread {
                    camera: name,
                    reason: "died while starting".into(),
                })
            }
        }
        let frames = FrameSubscriber::create(ipc, service)
            .map_err(|source| CaptureStartError::Ipc { camera: name.clone(), source })?;
        Ok(CaptureThread {
            name,
            requests: Some(req_tx),
            replies: rep_rx,
            frames,
            handle: Some(handle),
        })
    }

    fn transfer(&self, reason: &str) -> FrameError {
        FrameError::Transfer { camera: self.name.clone(), reason: reason.to_string() }
    }

    /// Ask for a frame (for request number `request`).
    pub(super) fn request(&self, request: u64) -> Result<(), FrameError> {
        let Some(tx) = &self.requests else { return Err(self.transfer("stopped")) };
        tx.try_send(request).map_err(|_| self.transfer("capture thread is not taking requests"))
    }

    /// The published frame's sequence number for `request`, by `deadline`.
    fn await_seq(&self, request: u64, deadline: Instant) -> Result<u64, FrameError> {
        loop {
            let wait = deadline.saturating_duration_since(Instant::now());
            match self.replies.recv_timeout(wait) {
                Ok(r) if r.request == request => return r.result,
                Ok(_) => continue, // a late answer to an earlier request
                Err(RecvTimeoutError::Timeout) => {
                    return Err(self.transfer("no frame within the capture timeout"))
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(self.transfer("capture thread ended"))
                }
            }
        }
    }

    /// The frame with sequence number `seq` from the frame service (older ones are skipped).
    fn take<T>(
        &self,
        seq: u64,
        receive: impl Fn(&FrameSubscriber) -> Result<Option<T>, crate::ipc::TransferError>,
        seq_of: impl Fn(&T) -> u64,
    ) -> Result<T, FrameError> {
        let failed = |e: crate::ipc::TransferError| self.transfer(&format!("frame service: {e}"));
        while let Some(frame) = receive(&self.frames).map_err(failed)? {
            if seq_of(&frame) == seq {
                return Ok(frame);
            }
        }
        Err(self.transfer(&format!("frame {seq} was published but not received")))
    }

    pub(super) fn laser_frame(
        &self,
        request: u64,
        deadline: Instant,
    ) -> Result<LaserFrame, FrameError> {
        let seq = self.await_seq(request, deadline)?;
        self.take(seq, FrameSubscriber::try_receive_laser, |f: &LaserFrame| f.meta.seq)
    }

    pub(super) fn stereo_frame(
        &self,
        request: u64,
        deadline: Instant,
    ) -> Result<StereoFrame, FrameError> {
        let seq = self.await_seq(request, deadline)?;
        self.take(seq, FrameSubscriber::try_receive_stereo, |f: &StereoFrame| f.meta.seq)
    }
}

impl Drop for CaptureThread {
    fn drop(&mut self) {
        // Closing the request channel ends the thread after its current capture.
        self.requests = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn serve(
    mut camera: Camera,
    publisher: &FramePublisher,
    requests: &Receiver<u64>,
    replies: &Sender<Reply>,
    retries: u32,
) {
    while let Ok(request) = requests.recv() {
        let mut result = camera.capture_into(publisher);
        let mut attempt = 0;
        while let Err(e) = &result {
            let Some(pause) = retry_after(e, attempt).filter(|_| attempt < retries) else { break };
            attempt += 1;
            tracing::warn!(camera = %camera.name(), attempt, "capture failed, retrying: {e}");
            std::thread::sleep(pause);
            result = camera.capture_into(publisher);
        }
        if replies.send(Reply { request, result }).is_err() {
            return;
        }
    }
}

/// How long to wait before capturing again after `error` (the `attempt`-th retry from 0), or
/// `None` when retrying cannot help: a missing device, a refused permission or a format the
/// device cannot give stay so until someone acts (the step goes on without the camera).
pub(super) fn retry_after(error: &FrameError, attempt: u32) -> Option<Duration> {
    let FrameError::Camera(e) = error else { return Some(Duration::from_millis(20)) };
    match e.kind() {
        ErrorKind::NotFound
        | ErrorKind::PermissionDenied
        | ErrorKind::Unsupported
        | ErrorKind::Rejected
        | ErrorKind::Interrupted => None,
        // The driver reopens a device that went away; give it time, doubling up to 0.4 s so
        // that the retries stay within a capture timeout.
        ErrorKind::Disconnected => Some(Duration::from_millis(100 << attempt.min(2))),
        _ => Some(Duration::from_millis(20)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dsloc_hal::CameraError;

    fn camera(e: CameraError) -> FrameError {
        FrameError::Camera(e)
    }

    #[test]
    fn a_permission_or_a_missing_device_is_not_retried() {
        let denied = camera(CameraError::PermissionDenied { device: "/dev/video0".into() });
        assert_eq!(retry_after(&denied, 0), None);
        let gone = CameraError::NotFound { device: "/dev/video0".into(), reason: "no".into() };
        assert_eq!(retry_after(&camera(gone), 0), None);
    }

    #[test]
    fn a_timeout_is_retried_at_once_and_a_disconnect_with_backoff() {
        let slow = camera(CameraError::Timeout { device: "/dev/video0".into(), timeout_ms: 5 });
        assert_eq!(retry_after(&slow, 3), Some(Duration::from_millis(20)));
        let away = CameraError::Disconnected { device: "/dev/video0".into(), reason: "EIO".into() };
        let away = camera(away);
        assert_eq!(retry_after(&away, 0), Some(Duration::from_millis(100)));
        assert_eq!(retry_after(&away, 1), Some(Duration::from_millis(200)));
        assert_eq!(retry_after(&away, 9), Some(Duration::from_millis(400)));
    }
}
