//! Writing EuRoC folders, for synthetic datasets in tests: what [`EurocStereo::open`] reads
//! back.
//!
//! [`EurocStereo::open`]: super::EurocStereo::open

use dsloc_hal::{GrayImage, Intrinsics, StereoCalibration};
use nalgebra::Isometry3;
use std::io;
use std::path::{Path, PathBuf};

/// Write a camera's `sensor.yaml` in the EuRoC dialect (with `%YAML:1.0`, `rate_hz: 20`).
///
/// `body_from_camera` is `T_BS`, translation in metres. Fails with `InvalidInput` when the
/// distortion has a `k3`, which the 4-coefficient radial-tangential model cannot hold.
pub fn write_sensor_yaml(
    path: &Path,
    intrinsics: &Intrinsics,
    body_from_camera: &Isometry3<f64>,
) -> io::Result<()> {
    let Intrinsics { width, height, fx, fy, cx, cy, distortion: [k1, k2, p1, p2, k3] } =
        *intrinsics;
    if k3 != 0.0 {
        let message = format!("{}: EuRoC's radial-tangential has no k3 ({k3})", path.display());
        return Err(io::Error::new(io::ErrorKind::InvalidInput, message));
    }
    let m = body_from_camera.to_homogeneous();
    let rows: Vec<String> = (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)].to_string()).collect::<Vec<_>>().join(", "))
        .collect();
    let text = format!(
        "%YAML:1.0\n\
         # General sensor definitions.\n\
         sensor_type: camera\n\
         comment: synthetic camera written by dsloc\n\
         \n\
         # Sensor extrinsics wrt. the body-frame.\n\
         T_BS:\n  cols: 4\n  rows: 4\n  data: [{}]\n\
         \n\
         # Camera specific definitions.\n\
         rate_hz: 20\n\
         resolution: [{width}, {height}]\n\
         camera_model: pinhole\n\
         intrinsics: [{fx}, {fy}, {cx}, {cy}] #fu, fv, cu, cv\n\
         distortion_model: radial-tangential\n\
         distortion_coefficients: [{k1}, {k2}, {p1}, {p2}]\n",
        rows.join(",\n         "),
    );
    std::fs::write(path, text)
}

/// Write a whole `<dir>/mav0/` tree: both cameras' `sensor.yaml`, `data.csv` and PNG images,
/// one `(stamp_ns, left, right)` per frame; returns the `mav0` path.
///
/// The body frame is the left camera's (`T_BS` of `cam0` is the identity), so
/// [`EurocStereo::open`](super::EurocStereo::open) gives back `calibration` except for
/// `left_mount` (the origin) and `rectified` (false), which the format does not hold.
pub fn write_folder(
    dir: &Path,
    calibration: &StereoCalibration,
    frames: &[(u64, GrayImage, GrayImage)],
) -> io::Result<PathBuf> {
    let mav0 = dir.join("mav0");
    let mut right_from_left = calibration.right_from_left();
    right_from_left.translation.vector /= 1000.0;
    let cameras = [
        ("cam0", &calibration.left, Isometry3::identity()),
        ("cam1", &calibration.right, right_from_left.inverse()),
    ];
    for (index, (name, intrinsics, body_from_camera)) in cameras.iter().enumerate() {
        let camera_dir = mav0.join(name);
        std::fs::create_dir_all(camera_dir.join("data"))?;
        write_sensor_yaml(&camera_dir.join("sensor.yaml"), intrinsics, body_from_camera)?;
        let mut csv = String::from("#timestamp [ns],filename\n");
        for (stamp, left, right) in frames {
            let file = format!("{stamp}.png");
            let image = if index == 0 { left } else { right };
            image.save_png(&camera_dir.join("data").join(&file)).map_err(io::Error::other)?;
            csv.push_str(&format!("{stamp},{file}\n"));
        }
        std::fs::write(camera_dir.join("data.csv"), csv)?;
    }
    Ok(mav0)
}
