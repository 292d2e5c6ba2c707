//! The laser calibration as a configuration fragment: a `[calibration.laser.laser_plane]`
//! table to put in place of the configuration's own, with the residuals as comments.

use super::laser::LaserCalibReport;
use dsloc_hal::LaserPlane;
use serde::Serialize;

#[derive(Serialize)]
struct Fragment<'a> {
    calibration: Calibration<'a>,
}

#[derive(Serialize)]
struct Calibration<'a> {
    laser: Laser<'a>,
}

#[derive(Serialize)]
struct Laser<'a> {
    laser_plane: &'a LaserPlane,
}

/// The TOML fragment for `report`; `source` (e.g. the image directory) goes into its header.
pub fn laser_fragment(report: &LaserCalibReport, source: &str) -> Result<String, toml::ser::Error> {
    let points: usize = report.views.iter().map(|v| v.inliers).sum();
    let mut s = format!(
        "# Laser plane by `dsloc calibrate laser` from {source}: {} views used, {} rejected,\n\
         # {points} stripe points, {:.3} mm RMS from the plane; the points lie {:.1} mm (RMS) \
         off one line.\n\
         # The plane is in the laser camera's frame (x right, y down, z along the optical \
         axis):\n\
         # points X with normal · X = distance_mm. Name this file in the configuration's \
         `include`,\n\
         # or replace its [calibration.laser.laser_plane] table with the one below.\n\n",
        report.views.len(),
        report.rejected.len(),
        report.rms_mm,
        report.line_spread_mm,
    );
    let laser = Laser { laser_plane: &report.plane };
    s += &toml::to_string(&Fragment { calibration: Calibration { laser } })?;
    Ok(s)
}
