//! `dsloc replay FILE.mcap`: re-run the localization of a recording offline, with a progress
//! bar, and check that the poses equal the recorded ones bit for bit.

use crate::config::Config;
use crate::daemon::{count_steps, replay};
use crate::record::Recording;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub(super) struct ReplayArgs {
    /// The recording (`dsloc run --record FILE.mcap`).
    file: PathBuf,
    /// The configuration to localize with (the run's own gives the run's poses).
    #[arg(long, default_value = "/etc/dsloc/dsloc.toml")]
    config: PathBuf,
    /// Print every step's pose (otherwise only differences and the summary).
    #[arg(long)]
    verbose: bool,
}

pub(super) fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let config = Config::load(&args.config)?;
    let recording = Recording::open(&args.file)?;
    let total = count_steps(&recording);
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed} (ETA {eta})")
            .context("progress bar template")?,
    );
    let summary = replay(&config, &recording, |s| {
        bar.inc(1);
        let line = format!(
            "step {:>4}: Z {:>8.1} mm  Y {:>8.1} mm  θ {:>7.2}°  {}",
            s.step,
            s.pose.z_mm,
            s.pose.y_mm,
            s.pose.theta_rad.to_degrees(),
            match (s.recorded, s.identical()) {
                (None, _) => "(no recorded pose)",
                (Some(_), true) => "= recorded",
                (Some(_), false) => "DIFFERS from the recorded pose",
            }
        );
        if args.verbose || (s.recorded.is_some() && !s.identical()) {
            // A hidden bar (not a terminal: a pipe, a CI log) drops what it is asked to print.
            if bar.is_hidden() {
                println!("{line}");
            } else {
                bar.println(line);
            }
        }
    })?;
    bar.finish_and_clear();
    let (pose, _) = summary.localizer.pose();
    println!(
        "{}: {} steps replayed, {} localized; {} poses identical to the recording, {} differ",
        args.file.display(),
        summary.steps,
        summary.accepted,
        summary.identical,
        summary.differing.len()
    );
    println!(
        "final pose: Z {:.1} mm, Y {:.1} mm, θ {:.2}°",
        pose.z_mm,
        pose.y_mm,
        pose.theta_rad.to_degrees()
    );
    if let Some(why) = &summary.truncated {
        println!("the recording is truncated (its writer was stopped hard): {why}");
    }
    if let Some((step, recorded, replayed)) = summary.differing.first() {
        anyhow::bail!(
            "step {step}: the replay gives {replayed:?}, the recording {recorded:?} \
             (a different configuration or build?)"
        );
    }
    Ok(())
}
