//! A camera calibration as a configuration fragment: the camera's intrinsics table, to put in
//! place of the configuration's own, with the errors as comments.

use super::CameraCalibReport;
use crate::calibrate::core::toml_fragment;

/// The camera a `calibrate camera` run calibrated, and its table in the configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibratedCamera {
    /// The laser camera: `[calibration.laser.intrinsics]`.
    Laser,
    /// The left stereo camera: `[calibration.stereo.left]`.
    Left,
    /// The right stereo camera: `[calibration.stereo.right]`.
    Right,
}

impl CalibratedCamera {
    /// Its table's key path.
    pub fn table(self) -> [&'static str; 3] {
        match self {
            CalibratedCamera::Laser => ["calibration", "laser", "intrinsics"],
            CalibratedCamera::Left => ["calibration", "stereo", "left"],
            CalibratedCamera::Right => ["calibration", "stereo", "right"],
        }
    }

    /// Its image folder in the capture layout (`dsloc capture --calibration`).
    pub fn folder(self) -> &'static str {
        match self {
            CalibratedCamera::Laser => "off",
            CalibratedCamera::Left => "left",
            CalibratedCamera::Right => "right",
        }
    }
}

/// The TOML fragment for `report` on `camera`; `source` (the folder) goes into its header.
pub fn camera_fragment(
    report: &CameraCalibReport,
    camera: CalibratedCamera,
    source: &str,
) -> Result<String, toml::ser::Error> {
    let [sfx, sfy, scx, scy] = report.sigma_px;
    let table = camera.table().join(".");
    let mut header = format!(
        "# Camera intrinsics by `dsloc calibrate camera` from {source}: {} views used, {} \
         rejected,\n\
         # {:.3} px RMS reprojection error; σ fx {sfx:.2}, fy {sfy:.2}, cx {scx:.2}, cy {scy:.2} \
         px.\n\
         # Name this file in the configuration's `include`, or replace its [{table}] table\n# with the one below.\n",
        report.views.len(),
        report.rejected.len(),
        report.rms_px,
    );
    if camera != CalibratedCamera::Laser {
        header += "# The stereo pair's R and T depend on both cameras' intrinsics: calibrate the \
                   pair with\n# `dsloc calibrate stereo` rather than one camera at a time.\n";
    }
    header += "\n";
    // As a `toml::Value` the keys come in name order, as this fragment has always had them.
    let intrinsics = toml::Value::try_from(report.intrinsics)?;
    toml_fragment(&header, &camera.table(), &intrinsics)
}
