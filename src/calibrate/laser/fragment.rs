//! The laser calibration as a configuration fragment: a `[calibration.laser.laser_plane]`
//! table to put in place of the configuration's own, with the residuals as comments.

use super::LaserCalibReport;
use crate::calibrate::core::toml_fragment;

/// The TOML fragment for `report`; `source` (e.g. the image directory) goes into its header.
pub fn laser_fragment(report: &LaserCalibReport, source: &str) -> Result<String, toml::ser::Error> {
    let points: usize = report.views.iter().map(|v| v.inliers).sum();
    let header = format!(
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
    toml_fragment(&header, &["calibration", "laser", "laser_plane"], &report.plane)
}
