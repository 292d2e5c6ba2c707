//! Fault injection for the simulated cameras: timeouts and hangs queued by a test, met one per
//! capture.

use crate::error::CameraError;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A fault injected into a simulated camera's capture (see [`SimCameraFaults`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraFault {
    /// The capture waits `after`, then fails with [`CameraError::Timeout`]: no frame, and the
    /// sequence number does not advance, as when a V4L2 device delivers no buffer in time.
    Timeout { after: Duration },
    /// The capture hangs this long, then delivers the frame it exposed when it began (pose and
    /// stamp of that moment): a frame stuck in the driver, late rather than lost. A consumer
    /// that takes it for a later request sees the world from where the robot was.
    Hang(Duration),
    /// The capture fails at once with [`CameraError::PermissionDenied`], as when the device
    /// node's group changed under a running daemon: retrying cannot help.
    PermissionDenied,
}

#[derive(Debug, Default)]
struct FaultQueue {
    pending: VecDeque<CameraFault>,
    injected: u64,
}

/// Fault injection for a simulated camera ([`super::SimLaserCamera::faults`],
/// [`crate::sim::stereo::SimStereoCamera::faults`]). Clones share the queue, so a test keeps one
/// while the camera captures on another thread. Each capture takes the next queued fault, in
/// the order given; with none queued the camera works normally.
#[derive(Debug, Clone, Default)]
pub struct SimCameraFaults(Arc<Mutex<FaultQueue>>);

impl SimCameraFaults {
    /// A queue with no faults.
    pub fn new() -> Self {
        SimCameraFaults::default()
    }

    fn queue(&self) -> std::sync::MutexGuard<'_, FaultQueue> {
        // The queue is plain data: a poisoned lock still holds a usable one.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The next `n` captures (after the faults already queued) meet `fault`.
    pub fn fail_next(&self, n: usize, fault: CameraFault) {
        self.queue().pending.extend(std::iter::repeat_n(fault, n));
    }

    /// Faults queued that no capture has met yet.
    pub fn pending(&self) -> usize {
        self.queue().pending.len()
    }

    /// Captures that met a fault so far.
    pub fn injected(&self) -> u64 {
        self.queue().injected
    }

    /// Forget every queued fault.
    pub fn clear(&self) {
        self.queue().pending.clear();
    }

    /// Meet the next queued fault, if any, at the start of a capture of `device`: wait it out,
    /// then `Err` for a timeout, `Ok` for a hang (and when nothing is queued).
    pub(crate) fn before_capture(&self, device: &str) -> Result<(), CameraError> {
        let fault = {
            let mut q = self.queue();
            let fault = q.pending.pop_front();
            q.injected += u64::from(fault.is_some());
            fault
        };
        match fault {
            None => Ok(()),
            Some(CameraFault::Hang(d)) => {
                std::thread::sleep(d);
                Ok(())
            }
            Some(CameraFault::PermissionDenied) => {
                Err(CameraError::PermissionDenied { device: device.into() })
            }
            Some(CameraFault::Timeout { after }) => {
                std::thread::sleep(after);
                let timeout_ms = u64::try_from(after.as_millis()).unwrap_or(u64::MAX);
                Err(CameraError::Timeout { device: device.into(), timeout_ms })
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod fault_tests {
    use super::*;
    use crate::camera::LaserLineCamera;
    use crate::sim::laser::{LaserSimParams, SimLaserCamera};
    use crate::sim::truth::GroundTruth;
    use crate::sim::world::World;
    use std::time::Instant;

    fn camera() -> SimLaserCamera {
        let text = "name = \"wall\"\n[[objects]]\nname = \"wall\"\nkind = \"wall\"\n\
                    closed = false\npolygon = [[1200, 6000], [1200, -6000]]\ntop_mm = 2400\n";
        let world = Arc::new(World::from_toml_str(text, "wall.toml").unwrap());
        let rig = crate::sim::default_rig();
        SimLaserCamera::new(world, rig.laser, LaserSimParams::default(), GroundTruth::default())
            .unwrap()
    }

    #[test]
    fn injected_timeouts_fail_after_their_wait_then_the_camera_recovers() {
        let mut cam = camera();
        let faults = cam.faults();
        faults.fail_next(2, CameraFault::Timeout { after: Duration::from_millis(30) });
        assert_eq!(faults.pending(), 2);
        // The camera runs on another thread, as the daemon's capture thread has it.
        let (results, cam) = std::thread::spawn(move || {
            let results: Vec<_> = (0..3)
                .map(|_| {
                    let t = Instant::now();
                    (cam.capture(), t.elapsed())
                })
                .collect();
            (results, cam)
        })
        .join()
        .unwrap();
        for (r, took) in &results[..2] {
            match r {
                Err(CameraError::Timeout { device, timeout_ms: 30 }) => {
                    assert_eq!(device, "sim:laser")
                }
                other => panic!("{other:?}"),
            }
            assert!(*took >= Duration::from_millis(30), "{took:?}");
        }
        // No frame was lost to the sequence numbers: the first good frame is 0.
        let frame = results[2].0.as_ref().unwrap();
        assert_eq!(frame.meta.seq, 0);
        assert_eq!((faults.pending(), faults.injected()), (0, 2));
        drop(cam);
    }

    #[test]
    fn a_hang_delays_the_frame_and_clear_forgets_faults() {
        let mut cam = camera();
        let faults = cam.faults();
        faults.fail_next(1, CameraFault::Hang(Duration::from_millis(60)));
        let (t, began) = (Instant::now(), crate::clock::now());
        let f = cam.capture().unwrap();
        assert!(t.elapsed() >= Duration::from_millis(60));
        // Exposed when the capture began: stamped then, not when it was delivered.
        assert_eq!(f.meta.seq, 0);
        assert!(f.meta.stamp.0 - began.0 < 40_000_000, "{:?} {began:?}", f.meta.stamp);
        faults.fail_next(5, CameraFault::Timeout { after: Duration::from_secs(10) });
        faults.clear();
        let t = Instant::now();
        assert_eq!(cam.capture().unwrap().meta.seq, 1);
        assert!(t.elapsed() < Duration::from_secs(5));
        assert_eq!(faults.injected(), 1);
    }
}
