//! The lab world (config/worlds/lab.toml) along the route its header describes: at every pose
//! the robot is clear of the furniture, the laser sees enough structure within the pipeline's
//! useful range (hits and corners, what trimmed ICP needs), and consecutive laser profiles
//! overlap. Run with `--nocapture` to see the per-pose table.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc_hal::geometry::Pose2;
use dsloc_hal::sim::laser::{laser_fan, LaserSimParams};
use dsloc_hal::sim::raycast::Surface;
use dsloc_hal::sim::world::World;
use std::path::PathBuf;

/// One step-wise move of the route.
#[derive(Debug, Clone, Copy)]
enum Step {
    /// Translate along the heading, mm.
    T(f64),
    /// Rotate in place, degrees counter-clockwise.
    R(f64),
}
use Step::{R, T};

/// The route of the lab.toml header, from the origin facing +z (keep the two in step).
const ROUTE: [Step; 20] = [
    T(700.0),
    T(500.0),
    R(20.0),
    R(40.0),
    R(30.0),
    T(600.0),
    T(400.0),
    R(30.0),
    R(30.0),
    R(30.0),
    T(500.0),
    T(700.0),
    R(20.0),
    R(40.0),
    R(30.0),
    T(400.0),
    T(600.0),
    R(30.0),
    R(30.0),
    R(30.0),
];

/// Laser hits farther than this from the emitter are of no use to the pipeline, mm.
const USEFUL_RANGE_MM: f64 = 1700.0;
/// Useful hits wanted at every pose.
const MIN_HITS: usize = 120;
/// Corners wanted in every profile.
const MIN_CORNERS: usize = 2;
/// The robot's radius plus a margin: the least distance from its centre to any face, mm.
const MIN_CLEARANCE_MM: f64 = 300.0;
/// Spacing of the clearance samples along a translation, mm.
const PATH_SAMPLE_MM: f64 = 50.0;
/// Consecutive hits farther apart than this belong to different segments, mm.
const JUMP_MM: f64 = 100.0;
/// Length of the profile pieces whose directions are compared at a corner, mm.
const CORNER_WINDOW_MM: f64 = 60.0;
/// A profile turning by more than this makes a corner, degrees.
const CORNER_TURN_DEG: f64 = 30.0;
/// Share of a profile's hits that must lie near the previous profile.
const MIN_OVERLAP: f64 = 0.4;
/// How near a hit must lie to one of the previous profile, mm.
const OVERLAP_TOL_MM: f64 = 20.0;

fn lab() -> World {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/worlds/lab.toml");
    World::load(&path).unwrap()
}

fn motion(step: Step) -> Pose2 {
    match step {
        T(mm) => Pose2::new(mm, 0.0, 0.0),
        R(deg) => Pose2::new(0.0, 0.0, deg.to_radians()),
    }
}

/// The start pose and the pose after each move.
fn route_poses() -> Vec<Pose2> {
    let mut poses = vec![Pose2::default()];
    for step in ROUTE {
        let last = *poses.last().unwrap();
        poses.push(last.compose(&motion(step)));
    }
    poses
}

/// The useful laser profile at `pose`: map `[z, y]` points in fan order (right to left), and
/// the indices of the objects lit.
fn profile(world: &World, pose: &Pose2) -> (Vec<[f64; 2]>, Vec<usize>) {
    let rig = dsloc_hal::sim::default_rig();
    let (_, hits) = laser_fan(world, &rig.laser, &LaserSimParams::default(), pose);
    let mut points = Vec::new();
    let mut objects = Vec::new();
    for h in hits.into_iter().flatten().filter(|h| h.range_mm <= USEFUL_RANGE_MM) {
        points.push([h.point.x, h.point.y]);
        if let Surface::Face(f) = h.surface {
            let o = world.faces[f].object;
            if !objects.contains(&o) {
                objects.push(o);
            }
        }
    }
    (points, objects)
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The unit direction of the least-squares line through `pts`, pointing from the first to the
/// last point.
fn fitted_direction(pts: &[[f64; 2]]) -> [f64; 2] {
    let n = pts.len() as f64;
    let mz = pts.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = pts.iter().map(|p| p[1]).sum::<f64>() / n;
    let (mut szz, mut syy, mut szy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dz, dy) = (p[0] - mz, p[1] - my);
        szz += dz * dz;
        syy += dy * dy;
        szy += dz * dy;
    }
    let phi = 0.5 * (2.0 * szy).atan2(szz - syy);
    let d = [phi.cos(), phi.sin()];
    let (first, last) = (pts[0], pts[pts.len() - 1]);
    if d[0] * (last[0] - first[0]) + d[1] * (last[1] - first[1]) < 0.0 {
        [-d[0], -d[1]]
    } else {
        d
    }
}

/// Corners of one unbroken piece of profile: places where the lines fitted to the
/// `CORNER_WINDOW_MM` before and after a hit differ by more than `CORNER_TURN_DEG`. A run of
/// such hits is one corner, reported at its sharpest hit.
fn segment_corners(seg: &[[f64; 2]], corners: &mut Vec<[f64; 2]>) {
    let mut arc = vec![0.0];
    for w in seg.windows(2) {
        arc.push(arc[arc.len() - 1] + dist(w[0], w[1]));
    }
    let total = arc[arc.len() - 1];
    let cos_turn = CORNER_TURN_DEG.to_radians().cos();
    // The current run of bent hits: (least cosine so far, its hit).
    let mut run: Option<(f64, [f64; 2])> = None;
    for i in 0..seg.len() {
        let mut cos = 1.0;
        if arc[i] >= CORNER_WINDOW_MM && total - arc[i] >= CORNER_WINDOW_MM {
            let lo = arc.partition_point(|&s| s < arc[i] - CORNER_WINDOW_MM);
            let hi = arc.partition_point(|&s| s <= arc[i] + CORNER_WINDOW_MM);
            let (before, after) = (&seg[lo..=i], &seg[i..hi]);
            if before.len() >= 2 && after.len() >= 2 {
                let (a, b) = (fitted_direction(before), fitted_direction(after));
                cos = a[0] * b[0] + a[1] * b[1];
            }
        }
        if cos < cos_turn {
            if run.is_none_or(|(least, _)| cos < least) {
                run = Some((cos, seg[i]));
            }
        } else if let Some((_, p)) = run.take() {
            corners.push(p);
        }
    }
    if let Some((_, p)) = run {
        corners.push(p);
    }
}

/// The corners of a profile in fan order: split where consecutive hits jump more than
/// `JUMP_MM`, then find the corners of each piece.
fn corners(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=points.len() {
        if i == points.len() || dist(points[i - 1], points[i]) > JUMP_MM {
            segment_corners(&points[start..i], &mut out);
            start = i;
        }
    }
    out
}

/// The share of `next`'s hits (map frame, seen from `next_pose`) that, carried into the frame
/// of `prev_pose`, lie within `OVERLAP_TOL_MM` of one of `prev`'s hits.
fn overlap(prev_pose: &Pose2, prev: &[[f64; 2]], next_pose: &Pose2, next: &[[f64; 2]]) -> f64 {
    if next.is_empty() {
        return 0.0;
    }
    let to_prev = prev_pose.inverse();
    let to_next = next_pose.inverse();
    let prev_local: Vec<[f64; 2]> = prev.iter().map(|&p| to_prev.transform_point(p)).collect();
    let step = prev_pose.between(next_pose);
    let near = next
        .iter()
        .map(|&p| step.transform_point(to_next.transform_point(p)))
        .filter(|&q| prev_local.iter().any(|&p| dist(p, q) <= OVERLAP_TOL_MM))
        .count();
    near as f64 / next.len() as f64
}

/// The least clearance at the poses and along each translation between them.
fn route_clearance(world: &World, poses: &[Pose2]) -> Vec<f64> {
    let mut out = vec![world.clearance_mm([poses[0].z_mm, poses[0].y_mm])];
    for (k, step) in ROUTE.iter().enumerate() {
        let from = poses[k];
        let mut least = world.clearance_mm([poses[k + 1].z_mm, poses[k + 1].y_mm]);
        if let T(mm) = *step {
            let n = (mm.abs() / PATH_SAMPLE_MM).ceil() as usize;
            for i in 0..=n {
                let p = from.compose(&Pose2::new(mm * i as f64 / n as f64, 0.0, 0.0));
                least = least.min(world.clearance_mm([p.z_mm, p.y_mm]));
            }
        }
        out.push(least);
    }
    out
}

#[test]
fn the_route_returns_to_the_start() {
    let end = *route_poses().last().unwrap();
    assert!(end.z_mm.hypot(end.y_mm) < 1.0 && end.theta_rad.abs() < 1e-9, "{end:?}");
}

#[test]
fn the_start_area_is_clear() {
    assert!(lab().clearance_mm([0.0, 0.0]) > 400.0);
}

#[test]
fn the_laser_sees_corners_and_overlap_along_the_route() {
    let world = lab();
    let poses = route_poses();
    let clearance = route_clearance(&world, &poses);
    let profiles: Vec<_> = poses.iter().map(|p| profile(&world, p)).collect();
    let mut failures = Vec::new();
    let mut table =
        String::from("  k  move      z      y    deg  clear  hits corners overlap  objects\n");
    for (k, pose) in poses.iter().enumerate() {
        let (points, objects) = &profiles[k];
        let found = corners(points);
        let corners = found.len();
        let ov = if k == 0 {
            f64::NAN
        } else {
            overlap(&poses[k - 1], &profiles[k - 1].0, pose, points)
        };
        let mv = match k.checked_sub(1).map(|i| ROUTE[i]) {
            None => "start".to_string(),
            Some(T(mm)) => format!("T{mm}"),
            Some(R(deg)) => format!("R{deg:+}"),
        };
        let names: Vec<&str> =
            objects.iter().map(|&o| world.objects[o].spec.name.as_str()).collect();
        table += &format!(
            "{k:3}  {mv:6} {:6.0} {:6.0} {:6.1} {:6.0} {:5} {:7} {:7.2}  {}\n",
            pose.z_mm,
            pose.y_mm,
            pose.theta_rad.to_degrees(),
            clearance[k],
            points.len(),
            corners,
            ov,
            names.join(", ")
        );
        let at: Vec<String> = found.iter().map(|c| format!("({:.0}, {:.0})", c[0], c[1])).collect();
        table += &format!("                corners at {}\n", at.join(" "));
        if clearance[k] < MIN_CLEARANCE_MM {
            failures.push(format!("pose {k}: clearance {:.0} mm", clearance[k]));
        }
        if points.len() < MIN_HITS {
            failures.push(format!("pose {k}: {} useful hits", points.len()));
        }
        if corners < MIN_CORNERS {
            failures.push(format!("pose {k}: {corners} corners"));
        }
        if k > 0 && ov < MIN_OVERLAP {
            failures.push(format!("pose {k}: overlap {ov:.2} with pose {}", k - 1));
        }
    }
    eprintln!("{table}");
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
}

#[test]
fn the_corner_counter_counts_box_corners() {
    // An L (one corner), a gap, then a U (two corners), sampled every 2 mm.
    let mut pts = Vec::new();
    for i in 0..=100 {
        pts.push([1000.0, -600.0 + 2.0 * i as f64]);
    }
    for i in 1..=100 {
        pts.push([1000.0 - 2.0 * i as f64, -400.0]);
    }
    let u = [[900.0, 0.0], [1100.0, 0.0], [1100.0, 300.0], [900.0, 300.0]];
    for w in u.windows(2) {
        for i in 0..100 {
            let t = i as f64 / 100.0;
            pts.push([w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])]);
        }
    }
    assert_eq!(corners(&pts).len(), 3);
    // A straight wall has none.
    let wall: Vec<[f64; 2]> = (0..500).map(|i| [1500.0, -500.0 + 2.0 * i as f64]).collect();
    assert_eq!(corners(&wall).len(), 0);
}
