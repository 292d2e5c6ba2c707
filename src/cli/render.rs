//! `dsloc sim render`: what the simulated sensors see at one pose, as PNG files.

use crate::config::Config;
use anyhow::Context;
use dsloc_hal::sim::sensor::as_streamed;
use dsloc_hal::sim::world::World;
use dsloc_hal::sim::{laser, stereo, topview};
use dsloc_hal::Pose2;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub(super) struct RenderArgs {
    /// Configuration file: calibration and simulator settings.
    #[arg(long, default_value = "config/dsloc.toml")]
    config: PathBuf,
    /// World file [default: the one the configuration names].
    #[arg(long)]
    world: Option<PathBuf>,
    /// Robot pose in the world: Z,Y,THETA in mm, mm and degrees.
    #[arg(long, value_parser = parse_pose, allow_hyphen_values = true)]
    pose: Pose2,
    /// Output folder (created).
    #[arg(long)]
    out: PathBuf,
    /// Scale of the top view, pixels per metre.
    #[arg(long, default_value_t = 120.0)]
    scale: f64,
}

fn parse_pose(s: &str) -> Result<Pose2, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [z, y, t] if v.iter().all(|x| x.is_finite()) => Ok(Pose2::new(z, y, t.to_radians())),
        _ => Err(format!("expected Z,Y,THETA (mm, mm, degrees), got {s:?}")),
    }
}

pub(super) fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let config = Config::load(&args.config)?;
    let world_path = args.world.clone().unwrap_or_else(|| config.world_path());
    let world = World::load(&world_path)?;
    let cal = &config.calibration;
    let sim = &config.sim;
    crate::output::prepare_folder(&args.out)?;

    // What the robot's sensors see: the rig as it truly is (`[sim.mismatch]`).
    let rig = sim.true_rig(cal);
    let (on, off) = laser::render_laser(&world, &rig.laser, &sim.laser, &args.pose, 0);
    let (left, right) = stereo::check_rectified(&cal.stereo)
        .and_then(|()| {
            let robot = args.pose.to_isometry3();
            stereo::render_stereo_at(&world, &rig.stereo, &sim.stereo, &robot, 0)
        })
        .map_err(|e| anyhow::anyhow!("calibration.stereo: {e}"))?;
    // As the drivers deliver them: through the MJPG round trip where a camera streams MJPG.
    let d = &config.devices;
    let streamed = |name: &str, format, img, quality| {
        as_streamed(name, format, quality, img)
            .with_context(|| format!("cannot encode the {name} image as MJPG"))
    };
    let (lq, sq) = (sim.laser.sensor.jpeg_quality, sim.stereo.sensor.jpeg_quality);
    let mut written = vec![
        ("laser.png", streamed("laser", d.laser_camera.pixel_format, on, lq)?),
        ("left.png", streamed("left", d.stereo_left.pixel_format, left, sq)?),
        ("right.png", streamed("right", d.stereo_right.pixel_format, right, sq)?),
    ];
    if let Some(off) = off {
        written.push(("laser_off.png", streamed("laser", d.laser_camera.pixel_format, off, lq)?));
    }
    for (name, img) in &written {
        img.save_png(&args.out.join(name))?;
    }
    let top = topview::render_top_view(
        &world,
        &args.pose,
        &cal.laser,
        &sim.laser,
        &cal.stereo,
        args.scale,
    );
    let top_path = args.out.join("top.png");
    top.save(&top_path).with_context(|| format!("cannot write {}", top_path.display()))?;

    let mut names: Vec<&str> = written.iter().map(|(n, _)| *n).collect();
    names.push("top.png");
    println!(
        "rendered {} at Z={:.0} mm Y={:.0} mm θ={:.1}°: {}",
        world_path.display(),
        args.pose.z_mm,
        args.pose.y_mm,
        args.pose.theta_rad.to_degrees(),
        names.join(" "),
    );
    let files: Vec<PathBuf> = names.iter().map(|n| args.out.join(n)).collect();
    super::wrote::folder(&args.out, &files, &super::wrote::count(files.len(), "image"));
    Ok(())
}
