//! The command line: `dsloc <command>`. Errors end here, as one readable message and a
//! non-zero exit code.

mod calibrate;
mod calibrate_errors;
mod capture;
mod check_config;
mod echo;
mod eval_rpe;
mod experiment;
mod goal;
mod pairs;
mod probe;
mod render;
mod replay;
mod route;
mod run;
mod scanmatch;
mod sim_pairs;
mod vision;
mod wrote;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Onboard localization for a step-wise mobile robot: TrICP on the laser profile and SIFT on
/// the stereo pair, fused with Dempster–Shafer evidence combination.
#[derive(Debug, Parser)]
#[command(name = "dsloc", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Load and validate a configuration file (and the world it names) as `dsloc run` would
    /// run on it; print every problem (on the robot: every device and calibration key unset).
    CheckConfig {
        #[arg(long, default_value = "/etc/dsloc/dsloc.toml")]
        config: PathBuf,
    },
    /// The daemon: localize, publish the pose over shared memory, move toward the goals.
    Run(run::RunArgs),
    /// Re-run the localization of a recording (`dsloc run --record`) offline; check that the
    /// poses equal the recorded ones bit for bit.
    Replay(replay::ReplayArgs),
    /// The paper's experiments on the simulator (Figs. 5, 6, 7, 9): a CSV, a PNG plot and a
    /// summary table each.
    Experiment(experiment::ExperimentArgs),
    /// Fit the fusion's error models and the U tables (paper, Steps 3–4) from simulator trials
    /// or a recording with ground truth; write them as a configuration fragment.
    CalibrateErrors(calibrate_errors::CalibrateErrorsArgs),
    /// Calibration tools (docs/calibration.md): the stereo pair and the laser plane from
    /// chessboard images, a camera's mount on the robot, and such images from the simulator.
    Calibrate {
        #[command(subcommand)]
        command: calibrate::CalibrateCommand,
    },
    /// Save synchronized frame sets for the calibration commands from the configured cameras
    /// (V4L2 or the simulator): DIR/left, DIR/right (stereo), DIR/off, DIR/on (laser camera).
    Capture(capture::CaptureArgs),
    /// List the V4L2 capture devices (with their formats) and the serial ports of this machine.
    Probe,
    /// The simulated robot.
    Sim {
        #[command(subcommand)]
        command: SimCommand,
    },
    /// Print what the daemon publishes over shared memory.
    Echo {
        #[command(subcommand)]
        command: EchoCommand,
    },
    /// Send the robot a goal on `dsloc/goal` (or cancel every goal); the daemon must be running.
    Goal(goal::GoalArgs),
    /// Scan-to-scan odometry with TrICP (or plain ICP) on a CARMEN 2-D laser log, from the
    /// odometry's guesses; writes the trajectory as TUM.
    Scanmatch(scanmatch::ScanmatchArgs),
    /// The relative pose error of a TUM trajectory against a reference (TUM or CARMEN log)
    /// over pairs one step-wise move apart.
    EvalRpe(eval_rpe::EvalRpeArgs),
    /// The vision path on recorded data.
    Vision {
        #[command(subcommand)]
        command: VisionCommand,
    },
}

#[derive(Debug, Subcommand)]
enum EchoCommand {
    /// The fused poses (`dsloc/pose`), one line each.
    Pose(echo::EchoArgs),
    /// The step reports (`dsloc/step`): each sensor's estimate, U and failure, the fusion.
    Step(echo::EchoArgs),
    /// The daemon's state transitions (`dsloc/status`).
    Status(echo::EchoArgs),
    /// The goal requests sent to the daemon (`dsloc/goal`).
    Goal(echo::EchoArgs),
}

#[derive(Debug, Subcommand)]
enum VisionCommand {
    /// Run the vision path over a EuRoC / ASL stereo folder (mav0/cam0, mav0/cam1): print each
    /// pair's landmarks and the motion since the previous pair.
    Euroc(vision::EurocArgs),
}

#[derive(Debug, Subcommand)]
enum SimCommand {
    /// Render the laser frame, the stereo pair and a top view of the world at a pose, as PNG.
    Render(render::RenderArgs),
    /// Drive the simulated robot along step-wise moves, run the laser path after each and
    /// print its error against the ground truth.
    Route(route::RouteArgs),
    /// Drive the simulated robot along the route and write each pair of consecutive laser
    /// profiles with the odometry's guess, TrICP's estimate and the truth (JSON lines).
    Pairs(sim_pairs::SimPairsArgs),
}

/// Parse the arguments, run the command, report failure on stderr.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging();
    if !crate::heap::keep_freed_memory() {
        tracing::debug!("the C library did not take the heap settings; step times may vary");
    }
    let result = match cli.command {
        Command::CheckConfig { config } => check_config::run(&config),
        Command::Run(args) => run::run(&args),
        Command::Replay(args) => replay::run(&args),
        Command::Experiment(args) => experiment::run(&args),
        Command::CalibrateErrors(args) => calibrate_errors::run(&args),
        Command::Calibrate { command } => calibrate::run(&command),
        Command::Capture(args) => capture::run(&args),
        Command::Probe => probe::run(),
        Command::Sim { command: SimCommand::Render(args) } => render::run(&args),
        Command::Sim { command: SimCommand::Route(args) } => route::run(&args),
        Command::Sim { command: SimCommand::Pairs(args) } => sim_pairs::run(&args),
        Command::Vision { command: VisionCommand::Euroc(args) } => vision::run(&args),
        Command::Echo { command: EchoCommand::Pose(args) } => echo::pose(&args),
        Command::Echo { command: EchoCommand::Step(args) } => echo::step(&args),
        Command::Echo { command: EchoCommand::Status(args) } => echo::status(&args),
        Command::Echo { command: EchoCommand::Goal(args) } => echo::goal(&args),
        Command::Goal(args) => goal::run(&args),
        Command::Scanmatch(args) => scanmatch::run(&args),
        Command::EvalRpe(args) => eval_rpe::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dsloc: error: {}", error_chain(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, leaving out a cause that its error already quotes.
fn error_chain(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !msg.contains(&cause) {
            msg = format!("{msg}: {cause}");
        }
    }
    msg
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("DSLOC_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let ansi = colour_wanted(
        std::io::IsTerminal::is_terminal(&std::io::stderr()),
        std::env::var_os("NO_COLOR").as_deref(),
    );
    // A second init (in tests) is harmless; ignore it.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(ansi)
        .try_init();
}

/// Colour only on a terminal, and not when `NO_COLOR` is set to anything but "" (no-color.org):
/// the journal, a CI log and `make run > run.log` get plain text.
fn colour_wanted(terminal: bool, no_color: Option<&std::ffi::OsStr>) -> bool {
    terminal && no_color.is_none_or(|v| v.is_empty())
}

#[cfg(test)]
mod tests {
    use super::colour_wanted;
    use std::ffi::OsStr;

    #[test]
    fn colour_only_on_a_terminal_without_no_color() {
        assert!(colour_wanted(true, None));
        assert!(colour_wanted(true, Some(OsStr::new(""))));
        assert!(!colour_wanted(true, Some(OsStr::new("1"))));
        assert!(!colour_wanted(false, None));
        assert!(!colour_wanted(false, Some(OsStr::new(""))));
    }
}
