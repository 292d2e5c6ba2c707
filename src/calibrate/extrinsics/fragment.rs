//! The calibrated mount as a configuration fragment: the camera's `Mount` table
//! (`[calibration.stereo.left_mount]` or `[calibration.laser.mount]`), with the evidence as
//! comments.

use super::{ExtrinsicsCamera, ExtrinsicsReport};
use crate::calibrate::core::toml_fragment;
use dsloc_hal::Mount;

/// The TOML fragment for `report` of `camera`; `source` (e.g. the image directory) goes into
/// its header.
pub fn extrinsics_fragment(
    report: &ExtrinsicsReport,
    camera: ExtrinsicsCamera,
    source: &str,
) -> Result<String, toml::ser::Error> {
    let worst = report.views.iter().map(|v| v.rms_px).fold(0.0, f64::max);
    let header = format!(
        "# Camera mount by `dsloc calibrate extrinsics` from {source}: {} images used, {} \
         rejected;\n\
         # corners reproject at most {worst:.3} px RMS; the images' estimates spread {:.3} mm, \
         {:.4}° (RMS).\n",
        report.views.len(),
        report.rejected.len(),
        report.spread_mm,
        report.spread_deg,
    );
    mount_fragment(&header, &report.mount, camera)
}

/// `header` (comment lines), then where the fragment goes and `mount` as `camera`'s table.
pub(crate) fn mount_fragment(
    header: &str,
    mount: &Mount,
    camera: ExtrinsicsCamera,
) -> Result<String, toml::ser::Error> {
    let (table, note) = match camera {
        ExtrinsicsCamera::Left => (
            ["calibration", "stereo", "left_mount"],
            "# The right camera follows from the stereo extrinsics ([calibration.stereo] R, T).\n",
        ),
        ExtrinsicsCamera::Laser => (["calibration", "laser", "mount"], ""),
    };
    let header = format!(
        "{header}# Name this file in the configuration's `include`, or replace its [{}]\n# \
         table with the one below.\n{note}\n",
        table.join(".")
    );
    toml_fragment(&header, &table, &round(mount))
}

/// The mount to a µm and a micro-degree: far below what the images resolve, easier to read.
fn round(m: &Mount) -> Mount {
    let r = |v: f64| (v * 1e6).round() / 1e6;
    let r3 = |v: f64| (v * 1e3).round() / 1e3;
    Mount {
        position_mm: m.position_mm.map(r3),
        yaw_deg: r(m.yaw_deg),
        pitch_deg: r(m.pitch_deg),
        roll_deg: r(m.roll_deg),
    }
}
