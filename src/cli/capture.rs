//! `dsloc capture --calibration DIR`: synchronized frame sets for the calibration commands
//! from the configured cameras (V4L2 or the simulator, opened as the daemon opens them); the
//! saving is in `crate::calibrate::capture`.

use super::wrote::count;
use crate::calibrate::{
    board_for_view, board_view_cameras, capture_view, prepare_capture_dir, CaptureError,
};
use crate::config::{Config, Purpose};
use anyhow::{bail, Context};
use dsloc_hal::sim::laser::SimLaserCamera;
use dsloc_hal::sim::stereo::SimStereoCamera;
use dsloc_hal::Move;
use std::collections::HashMap;
use std::io::BufRead;
use std::path::PathBuf;
use std::time::Duration;

mod sequence;

/// `dsloc capture`.
#[derive(Debug, clap::Args)]
pub(super) struct CaptureArgs {
    /// Save calibration frame sets into DIR: left/, right/ (stereo pair), off/, on/ (laser
    /// camera, laser off and on), NNN.png each. DIR must be new or empty.
    #[arg(long)]
    calibration: PathBuf,
    /// The configuration: which devices (devices.backend = "linux" or "sim").
    #[arg(long, default_value = "/etc/dsloc/dsloc.toml")]
    config: PathBuf,
    /// How many views to capture.
    #[arg(long, default_value_t = 10)]
    views: usize,
    /// Seconds to wait before each view after the first (time to move the board); without it,
    /// wait for Enter on standard input. With --moves: the wait before the robot starts.
    #[arg(long)]
    interval_s: Option<f64>,
    /// A rotation sequence for `calibrate extrinsics-sequence`: the robot makes these moves
    /// (T<mm> forward, R<degrees> counter-clockwise), a view before the first and after each,
    /// and DIR/poses.csv gets each view's pose from the wheel odometry. The robot moves: clear
    /// the space around it. Replaces --views.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, conflicts_with = "views")]
    moves: Vec<String>,
}

pub(super) fn run(args: &CaptureArgs) -> anyhow::Result<()> {
    if args.views == 0 {
        bail!("--views 0: capture at least one view");
    }
    if let Some(s) = args.interval_s {
        if !(s.is_finite() && (0.0..=3600.0).contains(&s)) {
            bail!("--interval-s {s}: must be within 0..=3600 seconds");
        }
    }
    let moves = args
        .moves
        .iter()
        .map(|m| crate::moves::parse_move(m).map_err(|e| anyhow::anyhow!("--moves: {e}")))
        .collect::<anyhow::Result<Vec<Move>>>()?;
    let config = Config::load_for(&args.config, Purpose::Capture)?;
    let dir = &args.calibration;
    // Before the devices open: a folder that cannot take the views costs nothing.
    crate::output::prepare_folder(dir)?;
    prepare_capture_dir(dir)?;
    let mut devices = crate::devices::open(&config)
        .with_context(|| format!("opening the devices of {}", args.config.display()))?;
    if !moves.is_empty() {
        return sequence::capture_sequence(&config, &mut devices, dir, &moves, args.interval_s);
    }
    println!(
        "capturing {} views from {} and {} into {}",
        args.views,
        devices.stereo.name(),
        devices.laser.name(),
        dir.display()
    );
    // The simulator's cameras per board shown (see `board_view_cameras`).
    let mut board_cameras: HashMap<usize, (SimStereoCamera, SimLaserCamera)> = HashMap::new();
    let mut files = Vec::new();
    for view in 0..args.views {
        if view > 0 {
            wait(view, args.interval_s)?;
        }
        let board = devices.sim.as_ref().and_then(|sim| Some((sim, board_for_view(sim, view)?)));
        let written = match board {
            Some((sim, board)) => {
                let cameras = match board_cameras.entry(board) {
                    std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                    std::collections::hash_map::Entry::Vacant(e) => {
                        let made = board_view_cameras(&config, sim, board)
                            .map_err(|source| CaptureError::Camera { view, source })?;
                        let Some(made) = made else { bail!("board {board}: not in the world") };
                        e.insert(made)
                    }
                };
                capture_view(&mut cameras.0, &mut cameras.1, dir, view)?
            }
            None => capture_view(devices.stereo.as_mut(), devices.laser.as_mut(), dir, view)?,
        };
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        println!("view {view}: {}", names.join(", "));
        files.extend(written);
    }
    let what = format!("{}, {}", count(args.views, "view"), count(files.len(), "image"));
    super::wrote::folder(dir, &files, &what);
    Ok(())
}

/// Let the user move the board: a fixed wait, or Enter on standard input.
fn wait(view: usize, interval_s: Option<f64>) -> Result<(), CaptureError> {
    wait_for(view, interval_s, &format!("move the board for view {view}, then press Enter"))
}

/// A fixed wait, or `prompt` and Enter on standard input.
fn wait_for(view: usize, interval_s: Option<f64>, prompt: &str) -> Result<(), CaptureError> {
    match interval_s {
        Some(s) => std::thread::sleep(Duration::from_secs_f64(s)),
        None => {
            println!("{prompt}");
            let mut line = String::new();
            let read = std::io::stdin().lock().read_line(&mut line);
            match read {
                Ok(0) => {
                    let reason = "standard input closed; use --interval-s to wait instead".into();
                    return Err(CaptureError::Wait { view, reason });
                }
                Ok(_) => {}
                Err(e) => return Err(CaptureError::Wait { view, reason: e.to_string() }),
            }
        }
    }
    Ok(())
}
