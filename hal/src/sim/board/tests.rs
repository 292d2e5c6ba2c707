//! The board's geometry and pattern, its world-file table, and what the cameras see of it.
#![allow(clippy::unwrap_used)]

use super::*;
use crate::sim::stereo::{render_stereo, StereoSimParams};
use crate::sim::world::World;
use crate::Pose2;

fn spec() -> BoardSpec {
    BoardSpec {
        name: "b".into(),
        cols: 9,
        rows: 6,
        square_mm: 40.0,
        margin_mm: None,
        center_mm: [1000.0, 0.0, 600.0],
        yaw_deg: 20.0,
        pitch_deg: -15.0,
        roll_deg: 10.0,
        black: 30.0,
        white: 220.0,
        marker_mm: None,
    }
}

#[test]
fn the_filtered_pattern_averages_the_square_wave_inside_the_pattern() {
    let wave = |x: f64, w: f64| filtered_pattern(x, 400.0, 40.0, w).1;
    for x in [0.3f64, 5.0, 39.0, 41.0, 70.0] {
        let exact = if x.rem_euclid(80.0) < 40.0 { 1.0 } else { -1.0 };
        assert_eq!(wave(x, 0.0), exact);
        assert!((wave(x, 0.5) - exact).abs() < 1e-9, "{x}");
    }
    // Centred on an edge, the box sees as much of either colour.
    assert!(wave(40.0, 4.0).abs() < 1e-9);
    assert!((wave(39.0, 4.0) - 0.5).abs() < 1e-9);
    // On the pattern's border, half the box is outside it (white, no wave).
    assert_eq!(filtered_pattern(400.0, 400.0, 40.0, 4.0).0, 0.5);
    assert_eq!(filtered_pattern(401.0, 400.0, 40.0, 0.0), (0.0, 0.0));
}

#[test]
fn the_pattern_fades_into_the_margin_without_a_dark_seam() {
    let board = Board::new(spec());
    // The top-right square is white (10 × 7 squares, the top-left one black).
    for a in [195.0, 199.0, 200.0, 201.0, 205.0] {
        assert!((board.value(a, -130.0, 3.0) - 220.0).abs() < 1e-3, "{a}");
    }
}

#[test]
fn a_ray_through_a_corner_hits_the_board_there() {
    let board = Board::new(spec());
    let origin = Vector3::new(0.0, 50.0, 600.0);
    let corner = board.spec.corner(3, 2);
    let d = (corner - origin).normalize();
    let hit = nearer_board_hit(std::slice::from_ref(&board), &origin, &d, None).unwrap();
    assert!((hit.point - corner).norm() < 1e-6);
    assert_eq!(hit.surface, Surface::Board(0));
    // The four squares around an inner corner alternate.
    let (a, b) = (hit.s_mm, hit.h_mm);
    let v = |da: f64, db: f64| board.value(a + da, b + db, 0.0);
    assert_eq!(v(-1.0, -1.0), v(1.0, 1.0));
    assert_ne!(v(-1.0, -1.0), v(1.0, -1.0));
}

#[test]
fn the_top_left_square_is_black_and_the_margin_white() {
    let board = Board::new(spec());
    assert_eq!(board.value(-190.0, -130.0, 0.0), 30.0);
    assert_eq!(board.value(-210.0, 0.0, 0.0), 220.0);
    let mut bad = spec();
    bad.white = 10.0;
    assert_eq!(bad.problem("boards[0]").unwrap().0, "boards[0].white");
}

const BOARD_TABLE: &str = "[[boards]]\ncols = 9\nrows = 6\nsquare_mm = 50\n\
                           center_mm = [1000, 0, 600]\npitch_deg = 10\n";

#[test]
fn a_world_file_takes_boards_and_refuses_unknown_keys() {
    let w = World::from_toml_str(&format!("name = \"b\"\n{BOARD_TABLE}"), "b.toml").unwrap();
    assert_eq!(w.boards.len(), 1);
    assert_eq!(w.boards[0].spec.margin(), 50.0);
    let text = format!("name = \"b\"\n{BOARD_TABLE}colour = 3\n");
    let e = World::from_toml_str(&text, "b.toml").unwrap_err().to_string();
    assert!(e.contains("boards[0]") && e.contains("colour"), "{e}");
}

#[test]
fn invalid_boards_name_the_key() {
    let text = format!("name = \"b\"\n{BOARD_TABLE}").replace("square_mm = 50", "square_mm = 0");
    let e = World::from_toml_str(&text, "b.toml").unwrap_err().to_string();
    assert!(e.contains("b.toml: boards[0].square_mm"), "{e}");
    let text = format!("name = \"b\"\n{BOARD_TABLE}").replace("cols = 9", "cols = 1");
    let e = World::from_toml_str(&text, "b.toml").unwrap_err().to_string();
    assert!(e.contains("boards[0].cols"), "{e}");
}

/// The left image of the default rig at the start pose, and the board's corner (i, j) in it.
fn render_with(extra: &str) -> (crate::GrayImage, World) {
    let world =
        World::from_toml_str(&format!("name = \"b\"\n{BOARD_TABLE}{extra}"), "b.toml").unwrap();
    let rig = crate::sim::default_rig();
    let params = StereoSimParams { noise_sigma: 0.0, ..StereoSimParams::default() };
    let (left, _) =
        render_stereo(&world, &rig.stereo, &params, &Pose2::new(0.0, 0.0, 0.0), 0).unwrap();
    (left, world)
}

fn pixel_of(world: &World, i: u32, j: u32) -> (f64, f64) {
    let rig = crate::sim::default_rig();
    let cam = rig.stereo.left_mount.robot_from_camera().inverse();
    let p = cam * nalgebra::Point3::from(world.boards[0].spec.corner(i, j));
    let px = rig.stereo.left.project(&p.coords).unwrap();
    (px.x, px.y)
}

#[test]
fn the_cameras_see_the_checker_around_each_projected_corner() {
    let (img, world) = render_with("");
    for (i, j) in [(0, 0), (8, 0), (4, 3), (8, 5)] {
        let (u, v) = pixel_of(&world, i, j);
        let at = |du: f64, dv: f64| i32::from(img.get((u + du) as u32, (v + dv) as u32).unwrap());
        let (a, b, c, d) = (at(-4.0, -4.0), at(4.0, -4.0), at(-4.0, 4.0), at(4.0, 4.0));
        assert!((a - d).abs() < 30 && (b - c).abs() < 30, "({i}, {j}): {a} {b} {c} {d}");
        assert!((a - b).abs() > 80, "({i}, {j}): {a} {b} {c} {d}");
    }
}

#[test]
fn a_nearer_wall_hides_the_board() {
    let wall = "[[objects]]\nname = \"w\"\nkind = \"wall\"\nclosed = false\n\
                polygon = [[800, 2000], [800, -2000]]\ntop_mm = 2400\n\
                texture = { pattern = \"plain\", base = 120 }\n";
    let (img, world) = render_with(wall);
    let (u, v) = pixel_of(&world, 4, 3);
    let (a, b) = (
        img.get(u as u32 - 4, v as u32 - 4).unwrap(),
        img.get(u as u32 + 4, v as u32 - 4).unwrap(),
    );
    assert!(i32::from(a).abs_diff(i32::from(b)) < 5, "{a} {b}");
}

#[test]
fn the_laser_line_falls_on_a_board_where_the_plane_meets_it() {
    use crate::sim::laser::{laser_fan, render_laser, LaserSimParams};
    let mut world = World::from_toml_str("name = \"empty\"\n", "empty.toml").unwrap();
    let rig = crate::sim::default_rig();
    let params = LaserSimParams::default();
    let pose = Pose2::default();
    // An empty world: the horizontal laser plane meets nothing.
    assert!(laser_fan(&world, &rig.laser, &params, &pose).1.iter().all(Option::is_none));
    let upright = BoardSpec {
        center_mm: [800.0, 0.0, 170.0],
        yaw_deg: 0.0,
        pitch_deg: 0.0,
        roll_deg: 0.0,
        ..spec()
    };
    world.boards = vec![Board::new(upright)];
    let (_, hits) = laser_fan(&world, &rig.laser, &params, &pose);
    let lit: Vec<_> = hits.iter().flatten().collect();
    assert!(lit.len() > 50, "{} rays on the board", lit.len());
    for h in &lit {
        assert_eq!(h.surface, Surface::Board(0));
        assert!((h.point.x - 800.0).abs() < 1e-6 && (h.point.z - 150.0).abs() < 1e-6, "{h:?}");
    }
    // The camera sees the stripe where the board point at 150 mm projects.
    let (on, off) = render_laser(&world, &rig.laser, &params, &pose, 0);
    let off = off.unwrap();
    let cam = rig.laser.mount.robot_from_camera().inverse();
    let px = rig.laser.intrinsics.project(&(cam * nalgebra::Point3::new(800.0, 0.0, 150.0)).coords);
    let (u, v) = (px.unwrap().x.round() as u32, px.unwrap().y);
    let diff = |r: u32| i32::from(on.get(u, r).unwrap()) - i32::from(off.get(u, r).unwrap());
    let brightest = (0..on.height()).max_by_key(|&r| diff(r)).unwrap();
    assert!((f64::from(brightest) - v).abs() <= 1.0, "stripe at row {brightest}, expected {v}");
    assert!(diff(brightest) > 100, "{}", diff(brightest));
}
