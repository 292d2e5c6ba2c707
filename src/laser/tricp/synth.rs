//! Synthetic laser profiles for tests and benchmarks: a range sensor ray-cast against wall
//! segments, noise-free (callers add their own noise).

use dsloc_hal::Pose2;

use crate::laser::ProfilePoint;

/// A wall: a segment between two points `[z, y]`, mm, in the world frame.
pub type Wall = [[f64; 2]; 2];

/// A planar range sensor at the robot origin, looking along +z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scanner {
    /// Rays (one per image column), spread evenly over the field of view.
    pub rays: usize,
    /// Field of view, radians.
    pub fov_rad: f64,
    /// Farthest range returned, mm (the paper's sensor: 1.7 m).
    pub max_range_mm: f64,
}

impl Default for Scanner {
    fn default() -> Self {
        Scanner { rays: 640, fov_rad: 90f64.to_radians(), max_range_mm: 1700.0 }
    }
}

/// The profile seen from `pose` (world frame): points in the robot frame, right to left, one
/// per ray that hits a wall within range.
pub fn scan(walls: &[Wall], pose: Pose2, scanner: &Scanner) -> Vec<ProfilePoint> {
    let to_robot = pose.inverse();
    let o = [pose.z_mm, pose.y_mm];
    let n = scanner.rays.max(1);
    let mut out = Vec::with_capacity(n);
    for col in 0..n {
        let f = if n == 1 { 0.5 } else { col as f64 / (n - 1) as f64 };
        let bearing = (f - 0.5) * scanner.fov_rad;
        let (s, c) = (pose.theta_rad + bearing).sin_cos();
        let hit = walls.iter().filter_map(|w| ray_hit(o, [c, s], w)).fold(f64::INFINITY, f64::min);
        if hit <= scanner.max_range_mm {
            let p = to_robot.transform_point([o[0] + hit * c, o[1] + hit * s]);
            let col = u32::try_from(col).unwrap_or(u32::MAX);
            out.push(ProfilePoint { z_mm: p[0], y_mm: p[1], column: col, row: 0.0, quality: 10.0 });
        }
    }
    out
}

/// Distance along the ray `o + t·d` to wall `w`, if it hits.
fn ray_hit(o: [f64; 2], d: [f64; 2], w: &Wall) -> Option<f64> {
    let e = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
    let ao = [w[0][0] - o[0], w[0][1] - o[1]];
    let denom = d[0] * e[1] - d[1] * e[0];
    if denom.abs() < 1e-12 {
        return None;
    }
    let t = (ao[0] * e[1] - ao[1] * e[0]) / denom;
    let u = (ao[0] * d[1] - ao[1] * d[0]) / denom;
    (t > 1e-9 && (0.0..=1.0).contains(&u)).then_some(t)
}

/// Walls joining consecutive `vertices` (open polyline).
pub fn polyline(vertices: &[[f64; 2]]) -> Vec<Wall> {
    vertices.windows(2).map(|v| [v[0], v[1]]).collect()
}

/// A polygonal room fragment seen from the origin: a front wall 1.4 m ahead with a step, side
/// walls, and a square pillar; five or more corners in view.
pub fn room_fragment() -> Vec<Wall> {
    let mut w = polyline(&[
        [-300.0, -800.0],
        [1400.0, -800.0],
        [1400.0, 300.0],
        [1000.0, 300.0],
        [1000.0, 800.0],
        [-300.0, 800.0],
    ]);
    w.extend(polyline(&[
        [700.0, -450.0],
        [900.0, -450.0],
        [900.0, -250.0],
        [700.0, -250.0],
        [700.0, -450.0],
    ]));
    w
}

/// An L-shaped inside corner: a front wall 1.3 m ahead meeting a left wall.
pub fn l_corner() -> Vec<Wall> {
    polyline(&[[1300.0, -1500.0], [1300.0, 400.0], [300.0, 400.0]])
}

/// A square box 1 m ahead, turned 45° so that two faces show.
pub fn diamond_box() -> Vec<Wall> {
    polyline(&[[1000.0, 0.0], [1200.0, 250.0], [1400.0, 0.0], [1200.0, -250.0], [1000.0, 0.0]])
}

/// A single straight wall 1.2 m ahead, wider than the view.
pub fn straight_wall() -> Vec<Wall> {
    vec![[[1200.0, -3000.0], [1200.0, 3000.0]]]
}

/// `walls` turned by `angle_rad` (counter-clockwise) about the world origin.
pub fn turned(walls: &[Wall], angle_rad: f64) -> Vec<Wall> {
    let r = Pose2::new(0.0, 0.0, angle_rad);
    walls.iter().map(|w| [r.transform_point(w[0]), r.transform_point(w[1])]).collect()
}
