//! A plan view of the world and the robot's sensors, for eyes: polygons filled by kind, a
//! 1 m grid, the robot, the stereo fields of view, the laser fan and its hits.

use super::laser::{laser_fan, LaserSimParams};
use super::world::World;
use crate::geometry::{LaserCameraCalibration, Pose2, StereoCalibration};
use image::{Rgb, RgbImage};
use imageproc::drawing::{
    draw_filled_circle_mut, draw_hollow_circle_mut, draw_line_segment_mut, draw_polygon_mut,
};
use imageproc::point::Point;

const MARGIN_MM: f64 = 500.0;
/// Range drawn for the stereo fields of view, mm.
const FOV_RANGE_MM: f64 = 2500.0;

/// Map `[z, y]` mm to image pixels: z up the image, y (left) to the image's left.
struct Frame {
    z_max: f64,
    y_max: f64,
    px_per_mm: f64,
}

impl Frame {
    fn px(&self, p: [f64; 2]) -> (f32, f32) {
        (
            ((self.y_max - p[1]) * self.px_per_mm) as f32,
            ((self.z_max - p[0]) * self.px_per_mm) as f32,
        )
    }
}

fn kind_colour(kind: &str) -> (Rgb<u8>, Rgb<u8>) {
    let fill = match kind {
        "wall" => [150, 150, 160],
        "box" | "device" => [200, 160, 100],
        "leg" => [120, 80, 50],
        "seat" | "chair" => [170, 110, 70],
        "shelf" => [140, 100, 60],
        "book" => [80, 120, 200],
        "panel" => [100, 170, 120],
        "table" => [190, 150, 110],
        "prism" => [190, 120, 180],
        _ => [170, 170, 170],
    };
    (Rgb(fill), Rgb([fill[0] / 3, fill[1] / 3, fill[2] / 3]))
}

/// Draw the world and the robot at `pose` at `scale_px_per_m` pixels per metre.
pub fn render_top_view(
    world: &World,
    pose: &Pose2,
    laser: &LaserCameraCalibration,
    laser_params: &LaserSimParams,
    stereo: &StereoCalibration,
    scale_px_per_m: f64,
) -> RgbImage {
    let (lo, hi) = world.bounds();
    let (lo, hi) = (
        [lo[0].min(pose.z_mm) - MARGIN_MM, lo[1].min(pose.y_mm) - MARGIN_MM],
        [hi[0].max(pose.z_mm) + MARGIN_MM, hi[1].max(pose.y_mm) + MARGIN_MM],
    );
    let px_per_mm = scale_px_per_m.clamp(1.0, 2000.0) / 1000.0;
    let w = (((hi[1] - lo[1]) * px_per_mm).ceil() as u32).clamp(1, 8000);
    let h = (((hi[0] - lo[0]) * px_per_mm).ceil() as u32).clamp(1, 8000);
    let fr = Frame { z_max: hi[0], y_max: hi[1], px_per_mm };
    let mut img = RgbImage::from_pixel(w, h, Rgb([250, 250, 245]));
    draw_grid(&mut img, &fr, lo, hi);
    // Tall things first, so low objects stay visible on top of them.
    let mut order: Vec<usize> = (0..world.objects.len()).collect();
    order.sort_by(|&a, &b| world.objects[b].spec.top_mm.total_cmp(&world.objects[a].spec.top_mm));
    for oi in order {
        let o = &world.objects[oi].spec;
        let (fill, line) = kind_colour(&o.kind);
        let pts: Vec<(f32, f32)> = o.polygon.iter().map(|&p| fr.px(p)).collect();
        if o.closed {
            fill_polygon(&mut img, &pts, fill);
        }
        let n = pts.len();
        let edges = if o.closed { n } else { n.saturating_sub(1) };
        for k in 0..edges {
            thick_line(&mut img, pts[k], pts[(k + 1) % n], line, if o.closed { 0 } else { 1 });
        }
    }
    draw_sensors(&mut img, &fr, world, pose, laser, laser_params, stereo);
    img
}

fn draw_grid(img: &mut RgbImage, fr: &Frame, lo: [f64; 2], hi: [f64; 2]) {
    let grid = Rgb([215, 215, 225]);
    let axis = Rgb([170, 170, 200]);
    let mut z = (lo[0] / 1000.0).ceil() * 1000.0;
    while z <= hi[0] {
        let c = if z == 0.0 { axis } else { grid };
        draw_line_segment_mut(img, fr.px([z, hi[1]]), fr.px([z, lo[1]]), c);
        z += 1000.0;
    }
    let mut y = (lo[1] / 1000.0).ceil() * 1000.0;
    while y <= hi[1] {
        let c = if y == 0.0 { axis } else { grid };
        draw_line_segment_mut(img, fr.px([hi[0], y]), fr.px([lo[0], y]), c);
        y += 1000.0;
    }
}

fn draw_sensors(
    img: &mut RgbImage,
    fr: &Frame,
    world: &World,
    pose: &Pose2,
    laser: &LaserCameraCalibration,
    laser_params: &LaserSimParams,
    stereo: &StereoCalibration,
) {
    // Stereo fields of view: a wedge per camera.
    let robot = pose.to_isometry3();
    let half = (f64::from(stereo.left.width) * 0.5 / stereo.left.fx).atan();
    for (cam, colour) in [
        (stereo.left_mount.robot_from_camera(), Rgb([60, 140, 230])),
        (stereo.robot_from_right(), Rgb([230, 140, 60])),
    ] {
        let wc = robot * cam;
        let c = wc.translation.vector;
        let axis = wc.rotation * nalgebra::Vector3::z();
        let yaw = axis.y.atan2(axis.x);
        let apex = fr.px([c.x, c.y]);
        for a in [yaw - half, yaw + half] {
            let end = [c.x + FOV_RANGE_MM * a.cos(), c.y + FOV_RANGE_MM * a.sin()];
            draw_line_segment_mut(img, apex, fr.px(end), colour);
        }
    }
    // The laser fan and where it lands.
    let (e, hits) = laser_fan(world, laser, laser_params, pose);
    let ep = fr.px([e.x, e.y]);
    let ray_colour = Rgb([255, 190, 190]);
    let step = (hits.len() / 24).max(1);
    for h in hits.iter().step_by(step).flatten() {
        draw_line_segment_mut(img, ep, fr.px([h.point.x, h.point.y]), ray_colour);
    }
    for h in hits.iter().flatten() {
        let (x, y) = fr.px([h.point.x, h.point.y]);
        draw_filled_circle_mut(img, (x as i32, y as i32), 1, Rgb([220, 0, 0]));
    }
    // The robot: body circle and heading.
    let r = (200.0 * fr.px_per_mm).max(3.0) as i32;
    let (cx, cy) = fr.px([pose.z_mm, pose.y_mm]);
    draw_hollow_circle_mut(img, (cx as i32, cy as i32), r, Rgb([20, 20, 20]));
    let nose = pose.transform_point([300.0, 0.0]);
    thick_line(img, (cx, cy), fr.px(nose), Rgb([20, 20, 20]), 1);
}

fn thick_line(img: &mut RgbImage, a: (f32, f32), b: (f32, f32), c: Rgb<u8>, r: i32) {
    for dx in -r..=r {
        for dy in -r..=r {
            let (ox, oy) = (dx as f32, dy as f32);
            draw_line_segment_mut(img, (a.0 + ox, a.1 + oy), (b.0 + ox, b.1 + oy), c);
        }
    }
}

/// imageproc rejects polygons whose first and last points coincide; drop repeats first.
fn fill_polygon(img: &mut RgbImage, pts: &[(f32, f32)], c: Rgb<u8>) {
    let mut ip: Vec<Point<i32>> = Vec::with_capacity(pts.len());
    for &(x, y) in pts {
        let p = Point::new(x.round() as i32, y.round() as i32);
        if ip.last() != Some(&p) {
            ip.push(p);
        }
    }
    while ip.len() > 1 && ip.first() == ip.last() {
        ip.pop();
    }
    if ip.len() >= 3 {
        draw_polygon_mut(img, &ip, c);
    }
}
