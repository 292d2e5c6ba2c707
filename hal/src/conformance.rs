//! Conformance checks written once and run against every backend of a device trait: the
//! simulator in CI, the real devices by hand (`cargo test -- --ignored` on the robot).
//!
//! Each check returns a description of the first violation instead of panicking, so it can be
//! used from tests and from a diagnostic command alike.

use crate::camera::{LaserLineCamera, StereoCamera};
use crate::error::CameraError;
use crate::frame::FrameMeta;
use crate::image::GrayImage;
use crate::wheel::{Move, WheelController, WheelState};
use std::time::Duration;

/// A violated expectation, in words.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{device}: {what}")]
pub struct Violation {
    pub device: String,
    pub what: String,
}

fn fail<T>(device: &str, what: impl Into<String>) -> Result<T, Violation> {
    Err(Violation { device: device.into(), what: what.into() })
}

/// Sequence numbers rise by one, stamps never go back.
fn check_meta(device: &str, prev: Option<FrameMeta>, meta: FrameMeta) -> Result<(), Violation> {
    if let Some(p) = prev {
        if meta.seq != p.seq + 1 {
            return fail(device, format!("sequence {} followed {}", meta.seq, p.seq));
        }
        if meta.stamp < p.stamp {
            return fail(device, format!("stamp went back: {:?} after {:?}", meta.stamp, p.stamp));
        }
    }
    Ok(())
}

fn check_size(
    device: &str,
    what: &str,
    img: &GrayImage,
    size: (u32, u32),
) -> Result<(), Violation> {
    if (img.width(), img.height()) != size || img.as_slice().is_empty() {
        return fail(
            device,
            format!("{what} is {}x{}, expected {}x{}", img.width(), img.height(), size.0, size.1),
        );
    }
    Ok(())
}

/// The shared part of the camera checks: a non-empty name, `frames` captures that succeed and
/// pass `check`, consecutive sequence numbers and monotonic stamps.
fn captures<F>(
    name: &str,
    frames: usize,
    mut capture: impl FnMut() -> Result<F, CameraError>,
    meta: impl Fn(&F) -> FrameMeta,
    check: impl Fn(&F) -> Result<(), Violation>,
) -> Result<(), Violation> {
    if name.is_empty() {
        return fail("(unnamed)", "name() is empty");
    }
    let mut prev = None;
    for i in 0..frames {
        let f = capture().or_else(|e| fail(name, format!("capture {i}: {e}")))?;
        check(&f)?;
        check_meta(name, prev, meta(&f))?;
        prev = Some(meta(&f));
    }
    Ok(())
}

/// Capture `frames` laser frames: sizes as expected, laser-off frames (when present) the same
/// size, sequence numbers consecutive, stamps monotonic.
pub fn laser_camera(
    cam: &mut dyn LaserLineCamera,
    frames: usize,
    size: (u32, u32),
) -> Result<(), Violation> {
    let name = cam.name().to_string();
    captures(
        &name,
        frames,
        || cam.capture(),
        |f| f.meta,
        |f| {
            check_size(&name, "laser-on frame", &f.laser_on, size)?;
            match &f.laser_off {
                Some(off) => check_size(&name, "laser-off frame", off, size),
                None => Ok(()),
            }
        },
    )
}

/// Capture `frames` stereo pairs: both images of the expected size, consecutive sequence
/// numbers, monotonic stamps, the two exposures within `max_skew` of each other.
pub fn stereo_camera(
    cam: &mut dyn StereoCamera,
    frames: usize,
    size: (u32, u32),
    max_skew: Duration,
) -> Result<(), Violation> {
    let name = cam.name().to_string();
    captures(
        &name,
        frames,
        || cam.capture(),
        |f| f.meta,
        |f| {
            check_size(&name, "left image", &f.left, size)?;
            check_size(&name, "right image", &f.right, size)?;
            let skew = f.meta.stamp.0.abs_diff(f.right_stamp.0);
            if u128::from(skew) > max_skew.as_nanos() {
                return fail(&name, format!("left and right exposures {skew} ns apart"));
            }
            Ok(())
        },
    )
}

/// Drive one short translation and one rotation: status idle before and after, heartbeat and
/// laser switching accepted, odometry of each move in the commanded direction and within
/// `tolerance` (a fraction) of the commanded size, nothing else moving.
pub fn wheel_controller(
    wheel: &mut dyn WheelController,
    translate_mm: f64,
    rotate_rad: f64,
    tolerance: f64,
    timeout: Duration,
) -> Result<(), Violation> {
    let name = wheel.name().to_string();
    let idle = |w: &mut dyn WheelController, when: &str| -> Result<(), Violation> {
        match w.status() {
            Ok(s) if s.state == WheelState::Idle => Ok(()),
            Ok(s) => fail(&name, format!("status {when} is {:?}, expected Idle", s.state)),
            Err(e) => fail(&name, format!("status {when}: {e}")),
        }
    };
    idle(wheel, "before moving")?;
    wheel.heartbeat().or_else(|e| fail(&name, format!("heartbeat: {e}")))?;
    wheel.set_laser(false).or_else(|e| fail(&name, format!("laser off: {e}")))?;
    wheel.set_laser(true).or_else(|e| fail(&name, format!("laser on: {e}")))?;

    let moves = [
        (Move::Translate { mm: translate_mm }, translate_mm),
        (Move::Rotate { rad: rotate_rad }, rotate_rad),
    ];
    for (mv, size) in moves {
        let odo = wheel.execute(mv, timeout).or_else(|e| fail(&name, format!("{mv:?}: {e}")))?;
        let (along, across) = match mv {
            // Off-axis motion in comparable units: mm, and radians as mm at 1 m.
            Move::Translate { .. } => (odo.dz_mm, odo.dy_mm.abs() + odo.dtheta_rad.abs() * 1000.0),
            Move::Rotate { .. } => (odo.dtheta_rad, (odo.dz_mm.abs() + odo.dy_mm.abs()) / 1000.0),
        };
        if (along - size).abs() > tolerance * size.abs() {
            return fail(
                &name,
                format!("{mv:?} measured {along:.4}, beyond {tolerance} of the command"),
            );
        }
        if across > tolerance * size.abs().max(1.0) {
            return fail(&name, format!("{mv:?} moved off its axis: {odo:?}"));
        }
        idle(wheel, "after a move")?;
    }
    wheel.stop().or_else(|e| fail(&name, format!("stop: {e}")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{LaserFrame, Stamp};
    use crate::mock::{ScriptedLaserCamera, ScriptedWheelController, WheelReply};
    use crate::wheel::{Odometry, WheelStatus};

    fn frame(seq: u64, stamp: u64) -> LaserFrame {
        LaserFrame {
            meta: FrameMeta { seq, stamp: Stamp(stamp) },
            laser_on: GrayImage::filled(8, 6, 0),
            laser_off: None,
        }
    }

    #[test]
    fn laser_check_accepts_a_good_camera() {
        let mut cam = ScriptedLaserCamera::new((0..3).map(|i| Ok(frame(i, 10 * i))));
        assert_eq!(laser_camera(&mut cam, 3, (8, 6)), Ok(()));
    }

    #[test]
    fn laser_check_catches_a_repeated_sequence_and_a_wrong_size() {
        let mut cam = ScriptedLaserCamera::new([Ok(frame(0, 0)), Ok(frame(0, 5))]);
        let v = laser_camera(&mut cam, 2, (8, 6)).unwrap_err();
        assert!(v.what.contains("sequence 0 followed 0"), "{v}");
        let mut cam = ScriptedLaserCamera::new([Ok(frame(0, 0))]);
        assert!(laser_camera(&mut cam, 1, (640, 480)).unwrap_err().what.contains("8x6"));
    }

    #[test]
    fn laser_check_reports_a_failed_capture() {
        let mut cam = ScriptedLaserCamera::new([]);
        let v = laser_camera(&mut cam, 1, (8, 6)).unwrap_err();
        assert!(v.what.contains("script exhausted"), "{v}");
    }

    #[test]
    fn wheel_check_catches_odometry_in_the_wrong_direction() {
        let idle = || {
            WheelReply::Status(WheelStatus {
                state: WheelState::Idle,
                stamp: Stamp(0),
                detail: String::new(),
            })
        };
        let mut w = ScriptedWheelController::new([
            idle(),
            WheelReply::Ok,
            WheelReply::Ok,
            WheelReply::Ok,
            WheelReply::Odometry(Odometry { dz_mm: -300.0, ..Odometry::default() }),
        ]);
        let v = wheel_controller(&mut w, 300.0, 0.3, 0.1, Duration::from_secs(1)).unwrap_err();
        assert!(v.what.contains("measured -300"), "{v}");
    }
}
