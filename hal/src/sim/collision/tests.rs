#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;

/// A thin wall across the way 1000 mm ahead, and a 200 mm box at Z 2000..2200 on the left.
fn world() -> World {
    let text = "name = \"hit\"\n\
        [[objects]]\nname = \"wall\"\nkind = \"wall\"\nclosed = false\n\
        polygon = [[1000, -500], [1000, 500]]\ntop_mm = 2000\n\
        [[objects]]\nname = \"box\"\nkind = \"box\"\ntop_mm = 500\n\
        polygon = [[2000, 800], [2200, 800], [2200, 1000], [2000, 1000]]\n";
    World::from_toml_str(text, "hit.toml").unwrap()
}

#[test]
fn a_translation_stops_where_the_disc_touches_the_wall() {
    let w = world();
    let f = contact_fraction(&w, 250.0, &Pose2::default(), &Pose2::new(1500.0, 0.0, 0.0)).unwrap();
    // The centre stops 250 mm short of the wall: at 750 of the 1500 mm.
    assert!((f * 1500.0 - 750.0).abs() < 0.01, "stopped after {} mm", f * 1500.0);
    let short = Pose2::new(700.0, 0.0, 0.0);
    assert_eq!(contact_fraction(&w, 250.0, &Pose2::default(), &short), None);
}

#[test]
fn a_body_against_the_wall_can_back_off_and_turn_but_not_push_on() {
    let w = world();
    let touching = Pose2::new(750.0, 0.0, 0.0);
    let on = contact_fraction(&w, 250.0, &touching, &Pose2::new(100.0, 0.0, 0.0));
    assert!(on.unwrap() < 1e-5, "{on:?}");
    assert_eq!(contact_fraction(&w, 250.0, &touching, &Pose2::new(-300.0, 0.0, 0.0)), None);
    assert_eq!(contact_fraction(&w, 250.0, &touching, &Pose2::new(0.0, 0.0, 1.0)), None);
    // A turn whose centre shifts a millimetre toward the wall (unequal wheels) still turns.
    let shifted_turn = Pose2::new(1.0, 0.0, 0.7);
    assert_eq!(contact_fraction(&w, 250.0, &touching, &shifted_turn), None);
}

#[test]
fn inside_a_closed_object_the_clearance_is_zero_and_off_it_the_plan_distance() {
    let w = world();
    assert_eq!(clearance_mm(&w, [2100.0, 900.0]), 0.0);
    assert!((clearance_mm(&w, [2100.0, 600.0]) - 200.0).abs() < 1e-9);
    assert!((clearance_mm(&w, [500.0, 0.0]) - 500.0).abs() < 1e-9);
}

#[test]
fn a_move_past_the_wall_in_a_turned_frame_hits_what_lies_on_its_path() {
    let w = world();
    // Facing +Y (90° left) from Z 2100, Y 0: the box is 800 mm ahead.
    let start = Pose2::new(2100.0, 0.0, std::f64::consts::FRAC_PI_2);
    let f = contact_fraction(&w, 100.0, &start, &Pose2::new(1000.0, 0.0, 0.0)).unwrap();
    assert!((f * 1000.0 - 700.0).abs() < 0.01, "stopped after {} mm", f * 1000.0);
    assert_eq!(contact_fraction(&w, 0.0, &start, &Pose2::new(1000.0, 0.0, 0.0)), None);
}
