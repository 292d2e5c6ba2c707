//! `dsloc vision euroc DIR`: the vision path over a EuRoC / ASL stereo folder: rectification,
//! landmarks and the motion between consecutive pairs, with counts and timing.

use crate::config::Config;
use crate::dataset::EurocStereo;
use crate::localize::{
    FrameError, Frames, LocalizeOptions, Localizer, LocalizerParams, Reference, Sensors,
};
use crate::stats::{median, quantile};
use crate::vision::VisionParams;
use anyhow::Context;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Debug, clap::Args)]
pub(super) struct EurocArgs {
    /// The folder holding `mav0/` (or `mav0/` itself).
    dir: PathBuf,
    /// Take `[vision]` from this configuration file (default: the built-in defaults).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override `vision.sift.max_features` (0: all).
    #[arg(long)]
    max_features: Option<u32>,
    /// Run the whole sequence this many times (for timing; the first run is printed).
    #[arg(long, default_value_t = 1)]
    repeat: u32,
    /// End with one machine-readable line of median stage times.
    #[arg(long)]
    timing: bool,
    /// The camera stands still over the folder (as in the first frames of EuRoC V1_01): the
    /// motion between pairs is then the error, and is reported as such.
    #[arg(long = "static")]
    still: bool,
}

#[derive(Default)]
struct Times {
    features: Vec<f64>,
    stereo: Vec<f64>,
    motion: Vec<f64>,
    total: Vec<f64>,
    keypoints: Vec<f64>,
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

pub(super) fn run(args: &EurocArgs) -> anyhow::Result<()> {
    let config = match &args.config {
        Some(path) => Config::load(path)?,
        None => Config { vision: VisionParams::default(), ..Config::default() },
    };
    let mut params = LocalizerParams::from_config(&config);
    if let Some(n) = args.max_features {
        params.vision.sift.max_features = n;
    }
    let data = EurocStereo::open(&args.dir)?;
    // The vision path as the robot runs it, each pair against the one before.
    params.stereo_calibration = data.calibration;
    params.options = LocalizeOptions {
        sensors: Sensors::VisionOnly,
        reference: Reference::PreviousFrame,
        ..LocalizeOptions::default()
    };
    let localizer = |p: &LocalizerParams| {
        Localizer::with_params(p.clone())
            .with_context(|| format!("{}: the cameras' calibration", data.root.display()))
    };
    let probe = localizer(&params)?;
    let rig = probe.rectifier().rig();
    println!(
        "{}: {} pairs; rectified: f {:.1} px, baseline {:.2} mm, {}x{}",
        data.root.display(),
        data.pairs.len(),
        rig.f,
        rig.baseline_mm,
        rig.width,
        rig.height
    );
    println!("pair  keypoints L/R  landmarks  |dv| p50 px  matched  inliers  resid px  Tz mm    Ty mm    θ °       U");
    let mut times = Times::default();
    let (mut t_err, mut r_err, mut dv_all, mut landmarks) = (vec![], vec![], vec![], vec![]);
    for run in 0..args.repeat.max(1) {
        let mut localizer = localizer(&params)?;
        for index in 0..data.pairs.len() {
            let stereo = data.load_pair(index)?;
            // A motion is estimated only against a previous view.
            let started = localizer.view().is_some();
            let frames = Frames { laser: Err(FrameError::NotUsed), stereo: Ok(stereo) };
            let evidence = localizer.localize(&frames).vision;
            // With the frame-to-frame reference the step's view is the next one's model.
            let Some(v) = localizer.view() else {
                println!(
                    "{index:>4}  no view: {}",
                    evidence.estimate.err().map_or(String::new(), |e| e.to_string())
                );
                continue;
            };
            times.features.push(ms(v.timing.features));
            times.stereo.push(ms(v.timing.stereo));
            times.keypoints.push((v.left_features + v.right_features) as f64 / 2.0);
            let mut total = v.timing.features + v.timing.stereo;
            if started {
                times.motion.push(ms(evidence.motion_time));
                total += evidence.motion_time;
            }
            times.total.push(ms(total));
            if run > 0 {
                continue;
            }
            let dv: Vec<f64> =
                v.landmarks.iter().map(|l| (l.left_px[1] - l.right_px[1]).abs()).collect();
            dv_all.extend(&dv);
            landmarks.push(v.landmarks.len() as f64);
            let head = format!(
                "{index:>4}  {:>5} / {:<5}  {:>9}  {:>11.3}",
                v.left_features,
                v.right_features,
                v.landmarks.len(),
                median(&dv)
            );
            match &evidence.estimate {
                Ok(e) => {
                    let m = e.motion;
                    t_err.push(m.z_mm.hypot(m.y_mm));
                    r_err.push(m.theta_rad.abs().to_degrees());
                    println!(
                        "{head}  {:>7}  {:>7}  {:>8.3}  {:>7.3}  {:>7.3}  {:>8.4}  {:.1}",
                        e.matched,
                        e.inliers,
                        e.residual_px,
                        m.z_mm,
                        m.y_mm,
                        m.theta_rad.to_degrees(),
                        evidence.uncertainty
                    );
                }
                Err(e) => println!("{head}  {e}"),
            }
        }
    }
    println!(
        "landmarks per pair: median {:.0}; rectified rows of stereo matches differ by {:.3} px (median), {:.3} px (90th percentile)",
        median(&landmarks),
        median(&dv_all),
        quantile(&dv_all, 0.9)
    );
    let what = if args.still {
        "error between consecutive pairs (the camera stands still)"
    } else {
        "motion between consecutive pairs (matched from a zero-motion guess: the folder has no odometry)"
    };
    println!(
        "{what}: |T| median {:.3} mm, max {:.3} mm; |θ| median {:.4}°, max {:.4}°",
        median(&t_err),
        t_err.iter().copied().fold(0.0, f64::max),
        median(&r_err),
        r_err.iter().copied().fold(0.0, f64::max)
    );
    if args.timing {
        println!(
            "rust median_ms: features={:.2} stereo={:.2} egomotion={:.2} total={:.2} keypoints_per_image={:.0} (features = remap + SIFT, both images in parallel; {} views)",
            median(&times.features),
            median(&times.stereo),
            median(&times.motion),
            median(&times.total),
            median(&times.keypoints),
            times.total.len()
        );
    }
    Ok(())
}
