//! A rotation sequence from the simulator, for `dsloc calibrate extrinsics-sequence`: the robot
//! makes step moves in an otherwise empty world with one chessboard standing still, and one
//! camera (the left stereo camera, or the laser camera with the laser off) takes an image
//! after each move. The poses file holds the odometry: the true moves, each with optional
//! Gaussian noise, composed from the start.

use super::error::SequenceError;
use super::poses::{write_poses, POSES_FILE};
use crate::calibrate::extrinsics::ExtrinsicsCamera;
use dsloc_hal::sim::board::{Board, BoardSpec};
use dsloc_hal::sim::laser::{render_laser, LaserSimParams};
use dsloc_hal::sim::stereo::{render_stereo, StereoSimParams};
use dsloc_hal::sim::unrectified::render_unrectified_stereo;
use dsloc_hal::sim::world::World;
use dsloc_hal::{GrayImage, LaserCameraCalibration, Move, Pose2, StereoCalibration};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};

/// The camera that takes the sequence, with how the simulator renders it.
#[derive(Debug, Clone)]
pub enum SequenceSimCamera {
    /// The left stereo camera (the pair is rendered, the left image kept).
    Left {
        /// The stereo calibration (its `left_mount` places the camera).
        calib: StereoCalibration,
        /// The stereo images' look.
        sim: StereoSimParams,
    },
    /// The laser camera's laser-off image.
    Laser {
        /// The laser camera's calibration (its `mount` places the camera).
        calib: LaserCameraCalibration,
        /// The laser images' look (use `calibration_exposure` for a visible board).
        sim: LaserSimParams,
    },
}

impl SequenceSimCamera {
    /// Which camera's folder the images go in.
    pub fn camera(&self) -> ExtrinsicsCamera {
        match self {
            SequenceSimCamera::Left { .. } => ExtrinsicsCamera::Left,
            SequenceSimCamera::Laser { .. } => ExtrinsicsCamera::Laser,
        }
    }
}

/// The board, the moves and the odometry's noise.
#[derive(Debug, Clone)]
pub struct SequenceSimParams {
    /// The board, standing still at its pose in the map frame.
    pub board: BoardSpec,
    /// The robot's moves from the start pose (the origin); one image before the first move
    /// and one after each.
    pub moves: Vec<Move>,
    /// Standard deviation of the odometry's error per move in Z and in Y, mm.
    pub odometry_sigma_mm: f64,
    /// Standard deviation of the odometry's error per move in θ, degrees.
    pub odometry_sigma_deg: f64,
    /// Seed of the odometry's noise.
    pub seed: u64,
}

/// One image of the sequence.
#[derive(Debug, Clone)]
pub struct SequenceFrame {
    /// The file name, `NNN.png`.
    pub name: String,
    /// The camera's image.
    pub image: GrayImage,
    /// Where the robot really was.
    pub truth: Pose2,
    /// Where its odometry says it was (the poses file).
    pub odometry: Pose2,
}

/// The default moves: turns of 15° both ways before and after a 300 mm straight move.
pub fn default_sequence_moves() -> Vec<Move> {
    let r = |deg: f64| Move::Rotate { rad: deg.to_radians() };
    vec![r(15.0), r(-30.0), r(15.0), Move::Translate { mm: 300.0 }, r(15.0), r(-30.0)]
}

/// The default board for `camera`'s sequence, in view throughout [`default_sequence_moves`]
/// for the simulated rig: 9x6, 50 mm squares 1.6 m ahead of the left camera, upright and a
/// little turned; 30 mm squares 1.3 m ahead of the laser camera, tilted to face it.
pub fn default_sequence_board(camera: ExtrinsicsCamera) -> BoardSpec {
    let (square_mm, center_mm, yaw_deg, pitch_deg) = match camera {
        ExtrinsicsCamera::Left => (50.0, [1600.0, 60.0, 600.0], -10.0, -5.0),
        ExtrinsicsCamera::Laser => (30.0, [1300.0, 0.0, 120.0], 8.0, 12.0),
    };
    BoardSpec {
        name: "sequence board".into(),
        center_mm,
        yaw_deg,
        pitch_deg,
        roll_deg: 2.0,
        ..BoardSpec::chessboard(9, 6, square_mm)
    }
}

/// A standard normal sample (Box–Muller).
fn normal(rng: &mut impl Rng) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// The true poses and the odometry's poses after each move, from the origin.
pub fn sequence_poses(params: &SequenceSimParams) -> Vec<(Pose2, Pose2)> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(params.seed);
    let (mut truth, mut odometry) = (Pose2::default(), Pose2::default());
    let mut out = vec![(truth, odometry)];
    for m in &params.moves {
        let step = match *m {
            Move::Translate { mm } => Pose2::new(mm, 0.0, 0.0),
            Move::Rotate { rad } => Pose2::new(0.0, 0.0, rad),
        };
        let noise = Pose2::new(
            params.odometry_sigma_mm * normal(&mut rng),
            params.odometry_sigma_mm * normal(&mut rng),
            params.odometry_sigma_deg.to_radians() * normal(&mut rng),
        );
        let measured = Pose2::new(
            step.z_mm + noise.z_mm,
            step.y_mm + noise.y_mm,
            step.theta_rad + noise.theta_rad,
        );
        truth = truth.compose(&step);
        odometry = odometry.compose(&measured);
        out.push((truth, odometry));
    }
    out
}

/// Render the sequence: one image per pose of [`sequence_poses`], frames numbered by image
/// so that the noise differs between them.
pub fn render_sequence(
    camera: &SequenceSimCamera,
    params: &SequenceSimParams,
) -> Result<Vec<SequenceFrame>, String> {
    if let Some((key, reason)) = params.board.problem("board") {
        return Err(format!("{key}: {reason}"));
    }
    let sigmas = [params.odometry_sigma_mm, params.odometry_sigma_deg];
    if !sigmas.iter().all(|s| s.is_finite() && *s >= 0.0) {
        return Err(format!("odometry noise {sigmas:?}: must be finite and >= 0"));
    }
    let mut world =
        World::from_toml_str("name = \"sequence\"\n", "sequence").map_err(|e| e.to_string())?;
    world.boards = vec![Board::new(params.board.clone())];
    let laser_sim = match camera {
        SequenceSimCamera::Laser { sim, .. } => {
            if let Some((key, reason)) = sim.validate("sim.laser").first() {
                return Err(format!("{key}: {reason}"));
            }
            Some(LaserSimParams { laser_off_frame: true, ..sim.clone() })
        }
        SequenceSimCamera::Left { .. } => None,
    };
    let mut frames = Vec::new();
    for (seq, (truth, odometry)) in sequence_poses(params).into_iter().enumerate() {
        let image = match (camera, &laser_sim) {
            (SequenceSimCamera::Left { calib, sim }, _) => {
                let render =
                    if calib.rectified { render_stereo } else { render_unrectified_stereo };
                render(&world, calib, sim, &truth, seq as u64)?.0
            }
            (SequenceSimCamera::Laser { calib, .. }, Some(sim)) => {
                render_laser(&world, calib, sim, &truth, seq as u64)
                    .1
                    .ok_or("the laser renderer gave no laser-off frame")?
            }
            (SequenceSimCamera::Laser { .. }, None) => return Err("no laser parameters".into()),
        };
        frames.push(SequenceFrame { name: format!("{seq:03}.png"), image, truth, odometry });
    }
    Ok(frames)
}

/// Write `frames` in the capture layout: `dir/left/NNN.png` or `dir/off/NNN.png` for `camera`,
/// and the odometry in `dir/poses.csv`. Returns the files written.
pub fn write_sequence(
    dir: &Path,
    camera: ExtrinsicsCamera,
    frames: &[SequenceFrame],
) -> Result<Vec<PathBuf>, SequenceError> {
    let folder = dir.join(camera.folder());
    std::fs::create_dir_all(&folder)
        .map_err(|source| SequenceError::Io { path: folder.clone(), source })?;
    let mut written = Vec::new();
    for f in frames {
        let path = folder.join(&f.name);
        f.image.save_png(&path).map_err(|e| SequenceError::Io {
            path: path.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
        written.push(path);
    }
    let poses: Vec<(String, Pose2)> = frames.iter().map(|f| (f.name.clone(), f.odometry)).collect();
    let path = dir.join(POSES_FILE);
    write_poses(&path, &poses)?;
    written.push(path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometry_without_noise_is_the_truth_and_with_noise_drifts() {
        let mut p = SequenceSimParams {
            board: default_sequence_board(ExtrinsicsCamera::Left),
            moves: default_sequence_moves(),
            odometry_sigma_mm: 0.0,
            odometry_sigma_deg: 0.0,
            seed: 1,
        };
        let poses = sequence_poses(&p);
        assert_eq!(poses.len(), 7);
        assert!(poses.iter().all(|(t, o)| t == o));
        let last = poses[6].0;
        assert!(
            (last.z_mm - 300.0).abs() < 1e-9 && (last.theta_rad + 15f64.to_radians()).abs() < 1e-12
        );
        p.odometry_sigma_mm = 2.0;
        p.odometry_sigma_deg = 0.3;
        let noisy = sequence_poses(&p);
        assert!(noisy.iter().skip(1).all(|(t, o)| t != o));
        assert_eq!(noisy, sequence_poses(&p), "reproducible from the seed");
    }
}
