//! `dsloc capture --calibration DIR --moves ...`: a rotation sequence for `calibrate
//! extrinsics-sequence`. A view where the robot stands, then a move and a view after each
//! move, and `DIR/poses.csv` with each view's pose from the wheel odometry. The simulator
//! shows its world's first board throughout, under a calibration session's lighting.

use crate::calibrate::{board_view_cameras, capture_view, write_poses, POSES_FILE};
use crate::cli::wrote::count;
use crate::config::Config;
use crate::devices::Devices;
use anyhow::{bail, Context};
use dsloc_hal::{LaserLineCamera, Move, Pose2, StereoCamera, WheelController};
use std::path::Path;
use std::time::Duration;

pub(super) fn capture_sequence(
    config: &Config,
    devices: &mut Devices,
    dir: &Path,
    moves: &[Move],
    interval_s: Option<f64>,
) -> anyhow::Result<()> {
    let mut board_cameras = match &devices.sim {
        Some(sim) if !sim.world.boards.is_empty() => board_view_cameras(config, sim, 0)
            .map_err(|source| crate::calibrate::CaptureError::Camera { view: 0, source })?,
        _ => None,
    };
    let Devices { stereo: own_stereo, laser: own_laser, wheel, .. } = devices;
    let (stereo, laser): (&mut dyn StereoCamera, &mut dyn LaserLineCamera) =
        match &mut board_cameras {
            Some((s, l)) => (s, l),
            None => (own_stereo.as_mut(), own_laser.as_mut()),
        };
    let names: Vec<String> = moves.iter().map(describe).collect();
    println!("capturing a view, then one after each move: {}", names.join(", "));
    super::wait_for(
        0,
        interval_s,
        "the robot is about to move: clear the space around it, then press Enter",
    )?;
    let timeout = Duration::from_secs_f64(config.daemon.move_timeout_s);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    let mut poses: Vec<(String, Pose2)> = Vec::new();
    let poses_path = dir.join(POSES_FILE);
    let mut files = Vec::new();
    for view in 0..=moves.len() {
        if let Some(mv) = view.checked_sub(1).and_then(|k| moves.get(k)) {
            let odo = match wheel.execute(*mv, timeout) {
                Ok(odo) => odo,
                Err(e) => {
                    // The base may be moving: stop it, keep what was captured.
                    let stopped = wheel.stop();
                    write_poses(&poses_path, &poses)?;
                    let stop = stopped.err().map(|s| format!("; stopping failed too: {s}"));
                    bail!(
                        "move {} before view {view}: {e}{}; {} views and their poses kept in {}",
                        describe(mv),
                        stop.unwrap_or_default(),
                        poses.len(),
                        dir.display()
                    );
                }
            };
            pose = pose.compose(&Pose2::new(odo.dz_mm, odo.dy_mm, odo.dtheta_rad));
        }
        let written = capture_view(stereo, laser, dir, view)?;
        let name = format!("{view:03}.png");
        println!(
            "view {view} at z {:.1} mm, y {:.1} mm, θ {:.2}°: {}",
            pose.z_mm,
            pose.y_mm,
            pose.theta_rad.to_degrees(),
            written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        );
        files.extend(written);
        poses.push((name, pose));
        // Written after every view, so an interrupted session keeps its poses.
        write_poses(&poses_path, &poses).with_context(|| "writing the poses")?;
    }
    let (views, images) = (count(poses.len(), "view"), count(files.len(), "image"));
    let what = format!("{views}, {images} and {POSES_FILE}");
    files.push(poses_path);
    crate::cli::wrote::folder(dir, &files, &what);
    Ok(())
}

/// A move as `--moves` writes it (to a micro-degree: R15, not R14.999999999999998).
fn describe(mv: &Move) -> String {
    let round = |v: f64| (v * 1e6).round() / 1e6;
    match *mv {
        Move::Translate { mm } => format!("T{}", round(mm)),
        Move::Rotate { rad } => format!("R{}", round(rad.to_degrees())),
    }
}
