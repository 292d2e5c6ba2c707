use super::*;

fn params() -> PlannerParams {
    PlannerParams::default()
}

/// Follow the plan from `start`, executing each move exactly, until arrival.
fn drive(start: Pose2, goal: Pose2) -> (Pose2, Vec<Move>) {
    let mut pose = start;
    let mut moves = Vec::new();
    for _ in 0..100 {
        match next_move(&pose, &goal, &params()) {
            Plan::Arrived => return (pose, moves),
            Plan::Move(m) => {
                assert_eq!(check_move(&m, &params()), Ok(()), "{m:?} from {pose:?}");
                let motion = match m {
                    Move::Translate { mm } => Pose2::new(mm, 0.0, 0.0),
                    Move::Rotate { rad } => Pose2::new(0.0, 0.0, rad),
                };
                pose = pose.compose(&motion);
                moves.push(m);
            }
        }
    }
    panic!("no arrival from {start:?} at {goal:?}: {moves:?}");
}

#[test]
fn goals_all_around_are_reached_in_bounded_steps() {
    for k in 0..24 {
        let a = (k as f64 * 15.0).to_radians();
        for r in [400.0, 1000.0, 2300.0] {
            let goal = Pose2::new(r * a.cos(), r * a.sin(), (k as f64 * 37.0).to_radians());
            let (end, moves) = drive(Pose2::new(100.0, -50.0, 0.3), goal);
            let e = end.between(&goal);
            assert!(e.z_mm.hypot(e.y_mm) <= 150.0, "{goal:?}: ended at {end:?}");
            assert!(wrap_angle(e.theta_rad).abs() <= 5f64.to_radians(), "{goal:?}: {end:?}");
            assert!(moves.len() < 20, "{goal:?}: {} moves", moves.len());
        }
    }
}

#[test]
fn long_legs_split_evenly_and_short_ones_round_up() {
    let p = params();
    let plan = |z: f64| next_move(&Pose2::default(), &Pose2::new(z, 0.0, 0.0), &p);
    assert_eq!(plan(700.0), Plan::Move(Move::Translate { mm: 700.0 }));
    assert_eq!(plan(2000.0), Plan::Move(Move::Translate { mm: 800.0 }));
    // 900 mm: 800 + 100 would leave a step below the bounds; 450 + 450 does not.
    assert_eq!(plan(900.0), Plan::Move(Move::Translate { mm: 450.0 }));
    assert_eq!(plan(200.0), Plan::Move(Move::Translate { mm: 300.0 }));
    assert_eq!(plan(100.0), Plan::Arrived);
    let turn = |deg: f64| {
        let a = deg.to_radians();
        match next_move(&Pose2::default(), &Pose2::new(1000.0 * a.cos(), 1000.0 * a.sin(), a), &p) {
            Plan::Move(Move::Rotate { rad }) => rad.to_degrees(),
            other => panic!("{deg}°: {other:?}"),
        }
    };
    assert!((turn(90.0) - 40.0).abs() < 1e-9, "{}", turn(90.0));
    // 45°: 40° + 5° would leave a turn below the bounds; 22.5° + 22.5° does not.
    assert!((turn(45.0) - 22.5).abs() < 1e-9, "{}", turn(45.0));
    assert!((turn(-30.0) + 30.0).abs() < 1e-9, "{}", turn(-30.0));
}

#[test]
fn moves_outside_the_bounds_are_refused() {
    let p = params();
    assert!(check_move(&Move::Translate { mm: 900.0 }, &p).is_err());
    assert!(check_move(&Move::Translate { mm: 100.0 }, &p).is_err());
    assert!(check_move(&Move::Translate { mm: f64::NAN }, &p).is_err());
    assert!(check_move(&Move::Rotate { rad: 50f64.to_radians() }, &p).is_err());
    assert!(check_move(&Move::Rotate { rad: -(30f64.to_radians()) }, &p).is_ok());
    assert!(check_move(&Move::Translate { mm: -400.0 }, &p).is_ok());
}

#[test]
fn the_defaults_are_valid_and_bad_bounds_are_named() {
    assert!(params().validate("planner").is_empty());
    let bad = PlannerParams { max_translate_mm: 400.0, position_tolerance_mm: 10.0, ..params() };
    let keys: Vec<String> = bad.validate("planner").into_iter().map(|(k, _)| k).collect();
    assert_eq!(keys, ["planner.max_translate_mm", "planner.position_tolerance_mm"]);
}
