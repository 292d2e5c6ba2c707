//! The stereo calibration as a configuration fragment: a `[calibration.stereo]` section to
//! put in place of the configuration's own, with the calibration's errors as comments.

use super::StereoCalibReport;
use crate::calibrate::core::toml_fragment;

/// The TOML fragment for `report`; `source` (e.g. the image directory) goes into its header.
pub fn stereo_fragment(
    report: &StereoCalibReport,
    source: &str,
) -> Result<String, toml::ser::Error> {
    let c = &report.calibration;
    let header = format!(
        "# Stereo calibration by `dsloc calibrate stereo` from {source}: {} view pairs used, {} \
         rejected.\n\
         # RMS reprojection error: left {:.3} px, right {:.3} px, stereo {:.3} px; after \
         rectification\n\
         # matching corners are {:.3} px (RMS) apart in rows. Baseline {:.2} mm.\n\
         # Name this file in the configuration's `include`, or replace its [calibration.stereo]\n# section with the tables below.\n\
         # left_mount is not observable from the images: set it to where the left camera sits.\n\n",
        report.views.len(),
        report.rejected.len(),
        report.rms_left_px,
        report.rms_right_px,
        report.rms_stereo_px,
        report.rectified_row_rms_px,
        c.baseline_mm(),
    );
    toml_fragment(&header, &["calibration", "stereo"], c)
}
