//! The mount calibrated from a rotation sequence as a configuration fragment: the camera's
//! `Mount` table, with the evidence and the given height as comments.

use super::report::SequenceReport;
use crate::calibrate::extrinsics::mount_fragment;
use crate::calibrate::extrinsics::ExtrinsicsCamera;

/// The TOML fragment for `report` of `camera`; `source` (e.g. the image directory) goes into
/// its header.
pub fn sequence_fragment(
    report: &SequenceReport,
    camera: ExtrinsicsCamera,
    source: &str,
) -> Result<String, toml::ser::Error> {
    let worst = report.views.iter().map(|v| v.rms_px).fold(0.0, f64::max);
    let header = format!(
        "# Camera mount by `dsloc calibrate extrinsics-sequence` from {source}: {} images used, \
         {} rejected;\n\
         # corners reproject {:.3} px RMS (worst image {worst:.3} px) under this mount and one \
         board pose;\n\
         # the pairs of moves fit to {:.3} mm, {:.4}° (RMS).\n\
         # The height, position_mm[2] = {:.1} mm, is not observable from planar motion: it is the \
         one given.\n",
        report.views.len(),
        report.rejected.len(),
        report.rms_px,
        report.pair_rms_mm,
        report.pair_rms_deg,
        report.height_mm,
    );
    mount_fragment(&header, &report.mount, camera)
}
