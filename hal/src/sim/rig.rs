//! The simulated robot's default sensor rig: the calibrations the lab world is laid out for.

use crate::geometry::{Intrinsics, LaserCameraCalibration, LaserPlane, Mount, StereoCalibration};
use nalgebra::Vector3;

/// Both calibrations of the simulated robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimRig {
    /// The laser range finder's camera and laser plane.
    pub laser: LaserCameraCalibration,
    /// The stereo pair (already rectified, as the simulator renders it).
    pub stereo: StereoCalibration,
}

/// Height of the default laser plane above the floor, mm.
pub const DEFAULT_LASER_HEIGHT_MM: f64 = 150.0;

/// The default rig: laser camera 300 mm up and 100 mm forward, pitched down 15°, fx = fy = 500
/// at 640 × 480 with mild barrel distortion, seeing a horizontal laser plane 150 mm above the
/// floor; a level stereo pair 600 mm up with a 120 mm baseline (left camera 60 mm left of the
/// centre line), fx = fy = 500, rectified.
pub fn default_rig() -> SimRig {
    let laser_intr = Intrinsics {
        width: 640,
        height: 480,
        fx: 500.0,
        fy: 500.0,
        cx: 320.0,
        cy: 240.0,
        distortion: [-0.08, 0.012, 0.0, 0.0, 0.0],
    };
    let laser_mount =
        Mount { position_mm: [100.0, 0.0, 300.0], yaw_deg: 0.0, pitch_deg: 15.0, roll_deg: 0.0 };
    let stereo_intr = Intrinsics { distortion: [0.0; 5], ..laser_intr };
    SimRig {
        laser: LaserCameraCalibration {
            intrinsics: laser_intr,
            mount: laser_mount,
            laser_plane: horizontal_laser_plane(&laser_mount, DEFAULT_LASER_HEIGHT_MM),
        },
        stereo: StereoCalibration {
            left: stereo_intr,
            right: stereo_intr,
            rotation_right_from_left: [0.0; 3],
            translation_right_from_left_mm: [-120.0, 0.0, 0.0],
            left_mount: Mount {
                position_mm: [50.0, 60.0, 600.0],
                yaw_deg: 0.0,
                pitch_deg: 0.0,
                roll_deg: 0.0,
            },
            rectified: true,
        },
    }
}

/// The horizontal plane `height_mm` above the floor, in the frame of a camera on `mount`,
/// with the normal pointing away from the camera (positive distance).
pub fn horizontal_laser_plane(mount: &Mount, height_mm: f64) -> LaserPlane {
    // Robot plane: up · X = height. Camera frame: (Rᵀ up) · X_c = height − t_up.
    let n = mount.rotation().transpose() * Vector3::z();
    let d = height_mm - mount.position_mm[2];
    let (n, d) = if d < 0.0 { (-n, -d) } else { (n, d) };
    LaserPlane { normal: [n.x, n.y, n.z], distance_mm: d }
}
