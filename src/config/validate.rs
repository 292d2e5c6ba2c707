//! Checks on values that parse but may not make sense. Every check adds a [`Problem`] naming
//! the key; nothing stops at the first.

use super::{Backend, Config, Problem};
use dsloc_hal::problems::Problems;
use dsloc_hal::{Intrinsics, LaserCameraCalibration, Mount, StereoCalibration};

pub(super) fn validate(c: &Config) -> Vec<Problem> {
    let mut p = Problems::new("");
    let d = &c.devices;
    p.extend(d.laser_camera.validate("devices.laser_camera"));
    p.extend(d.stereo_left.validate("devices.stereo_left"));
    p.extend(d.stereo_right.validate("devices.stereo_right"));
    p.extend(d.wheel.validate("devices.wheel"));
    p.extend(c.sim.laser.validate("sim.laser"));
    p.extend(c.sim.stereo.validate("sim.stereo"));
    p.extend(c.sim.base.validate("sim.base"));
    let s = &c.sim.start_pose;
    p.finite("sim.start_pose", &[s.z_mm, s.y_mm, s.theta_deg]);

    laser(&mut p, "calibration.laser", &c.calibration.laser);
    stereo(&mut p, "calibration.stereo", &c.calibration.stereo);

    if d.backend == Backend::Linux {
        let sizes = [
            ("devices.laser_camera", &d.laser_camera, &c.calibration.laser.intrinsics),
            ("devices.stereo_left", &d.stereo_left, &c.calibration.stereo.left),
            ("devices.stereo_right", &d.stereo_right, &c.calibration.stereo.right),
        ];
        for (key, dev, k) in sizes {
            if (dev.width, dev.height) != (k.width, k.height) {
                p.add(
                    &format!("{key}.width"),
                    format!(
                        "capture size {}x{} differs from the calibrated {}x{}",
                        dev.width, dev.height, k.width, k.height
                    ),
                );
            }
        }
    }
    if d.backend == Backend::Sim {
        let world = c.world_path();
        if let Err(e) = dsloc_hal::sim::world::World::load(&world) {
            p.add("sim.world", e.to_string());
        }
    }
    p.into_vec().into_iter().map(|(key, reason)| Problem { key, reason }).collect()
}

fn intrinsics(p: &mut Problems, key: &str, k: &Intrinsics) {
    if k.width == 0 || k.height == 0 {
        p.add(&format!("{key}.width"), "image size must be positive");
    }
    if !p.finite(key, &[k.fx, k.fy, k.cx, k.cy]) {
        return;
    }
    p.finite(&format!("{key}.distortion"), &k.distortion);
    if k.fx <= 0.0 || k.fy <= 0.0 {
        p.add(&format!("{key}.fx"), "focal lengths must be positive");
    }
    if !(0.0..=f64::from(k.width)).contains(&k.cx) || !(0.0..=f64::from(k.height)).contains(&k.cy) {
        p.add(&format!("{key}.cx"), "principal point must lie inside the image");
    }
}

fn mount(p: &mut Problems, key: &str, m: &Mount) {
    p.finite(&format!("{key}.position_mm"), &m.position_mm);
    p.finite(key, &[m.yaw_deg, m.pitch_deg, m.roll_deg]);
    if m.pitch_deg.abs() >= 90.0 || m.roll_deg.abs() > 180.0 || m.yaw_deg.abs() > 180.0 {
        p.add(
            &format!("{key}.pitch_deg"),
            "angles out of range (|pitch| < 90, |yaw|, |roll| ≤ 180)",
        );
    }
}

fn laser(p: &mut Problems, key: &str, l: &LaserCameraCalibration) {
    intrinsics(p, &format!("{key}.intrinsics"), &l.intrinsics);
    mount(p, &format!("{key}.mount"), &l.mount);
    let plane = format!("{key}.laser_plane");
    if !p.finite(&plane, &l.laser_plane.normal) || !p.finite(&plane, &[l.laser_plane.distance_mm]) {
        return;
    }
    match l.laser_plane.normalized() {
        None => p.add(&format!("{plane}.normal"), "normal must not be zero"),
        // The camera must see the plane from a distance, or triangulation is meaningless.
        Some((_, d)) if d.abs() < 10.0 => p.add(
            &format!("{plane}.distance_mm"),
            "the laser plane passes (nearly) through the camera centre: no triangulation baseline",
        ),
        Some(_) => {}
    }
}

fn stereo(p: &mut Problems, key: &str, s: &StereoCalibration) {
    intrinsics(p, &format!("{key}.left"), &s.left);
    intrinsics(p, &format!("{key}.right"), &s.right);
    mount(p, &format!("{key}.left_mount"), &s.left_mount);
    p.finite(&format!("{key}.rotation_right_from_left"), &s.rotation_right_from_left);
    if p.finite(&format!("{key}.translation_right_from_left_mm"), &s.translation_right_from_left_mm)
        && s.baseline_mm() < 1.0
    {
        p.add(&format!("{key}.translation_right_from_left_mm"), "baseline must be at least 1 mm");
    }
    if (s.left.width, s.left.height) != (s.right.width, s.right.height) {
        p.add(&format!("{key}.right.width"), "left and right images must have the same size");
    }
}
