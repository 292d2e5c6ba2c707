//! Generated goal messages (issue 17): any 48 bytes are a `GoalRequest` as another process may
//! publish it on `dsloc/goal`, checked by [`check_goal_request`] against a robot anywhere. A
//! goal is taken only when it is valid and within reach, and then as sent; anything else is
//! refused with the reason that applies, in a note that fits the status.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::fuzz;

use dsloc::daemon::{check_goal_request, refusal_note, Goal, GoalCommand, GoalRefused};
use dsloc::ipc::{GoalRequest, IPC_VERSION};
use dsloc_hal::Pose2;
use proptest::prelude::*;

/// A request from 48 bytes, field by field as the `#[repr(C)]` layout puts them.
fn from_bytes(b: &[u8; 48]) -> GoalRequest {
    let u32_at = |k: usize| u32::from_ne_bytes(b[k..k + 4].try_into().unwrap());
    let u64_at = |k: usize| u64::from_ne_bytes(b[k..k + 8].try_into().unwrap());
    GoalRequest {
        version: u32_at(0),
        kind: u32_at(4),
        sequence: u64_at(8),
        x_m: f64::from_bits(u64_at(16)),
        y_m: f64::from_bits(u64_at(24)),
        yaw_rad: f64::from_bits(u64_at(32)),
        use_yaw: u32_at(40),
        _reserved: u32_at(44),
    }
}

/// Coordinates a sender may put: near, far, huge, tiny, signed zeros, NaN, infinities.
fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -80.0..80.0f64,
        1 => any::<f64>(),
        1 => proptest::sample::select(vec![
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e308, -1e308, f64::MAX, f64::MIN,
            f64::MIN_POSITIVE, -0.0, 0.0, 5e-324, 50.0, -50.0,
        ]),
    ]
}

/// Requests mostly near valid ones (so that every branch is reached), and raw bytes.
fn request() -> impl Strategy<Value = GoalRequest> {
    let small = |valid: u32| prop_oneof![4 => Just(valid), 1 => 0..4u32, 1 => any::<u32>()];
    let shaped = (
        prop_oneof![6 => Just(IPC_VERSION), 1 => any::<u32>()],
        small(GoalRequest::GO_TO),
        any::<u64>(),
        coordinate(),
        coordinate(),
        coordinate(),
        small(1),
        any::<u32>(),
    )
        .prop_map(|(version, kind, sequence, x_m, y_m, yaw_rad, use_yaw, _reserved)| GoalRequest {
            version,
            kind,
            sequence,
            x_m,
            y_m,
            yaw_rad,
            use_yaw,
            _reserved,
        });
    prop_oneof![4 => shaped, 1 => any::<[u8; 48]>().prop_map(|b| from_bytes(&b))]
}

fn robot() -> impl Strategy<Value = Pose2> {
    (-60_000.0..60_000.0f64, -60_000.0..60_000.0f64, -7.0..7.0f64)
        .prop_map(|(z, y, t)| Pose2::new(z, y, t))
}

proptest! {
    #![proptest_config(fuzz::config("parse_goal", 1.0))]

    #[test]
    fn a_goal_is_taken_only_when_valid_and_within_reach(
        g in request(),
        robot in robot(),
        limit_m in 1.0..10_000.0f64,
    ) {
        let finite = [g.x_m, g.y_m, g.yaw_rad].iter().all(|v| v.is_finite());
        let distance_m = (g.x_m - robot.z_mm * 1e-3).hypot(g.y_m - robot.y_mm * 1e-3);
        match check_goal_request(&g, &robot, limit_m) {
            Ok(GoalCommand::Cancel) => {
                prop_assert_eq!(g.version, IPC_VERSION);
                prop_assert_eq!(g.kind, GoalRequest::CANCEL);
            }
            Ok(GoalCommand::GoTo(Goal::Pose { pose, use_heading })) => {
                prop_assert_eq!(g.version, IPC_VERSION);
                prop_assert_eq!(g.kind, GoalRequest::GO_TO);
                prop_assert!(g.use_yaw <= 1);
                prop_assert_eq!(use_heading, g.use_yaw == 1);
                prop_assert!(finite && distance_m <= limit_m, "{g:?} from {robot:?}");
                // As sent, in the library's units, and finite there too.
                prop_assert_eq!(pose, g.pose());
                prop_assert!(pose.z_mm.is_finite() && pose.y_mm.is_finite());
            }
            Ok(GoalCommand::GoTo(Goal::Move(m))) => prop_assert!(false, "a fixed move {m:?}"),
            Err(e) => {
                let note = refusal_note(g.sequence, &e);
                prop_assert!(note.len() < 96, "{note}");
                match e {
                    GoalRefused::Version(v) => {
                        prop_assert!(v == g.version && v != IPC_VERSION);
                    }
                    GoalRefused::UnknownKind(k) => {
                        prop_assert!(k == g.kind && k > 1 && g.version == IPC_VERSION);
                    }
                    GoalRefused::UseYaw(u) => {
                        prop_assert!(u == g.use_yaw && u > 1 && g.kind == GoalRequest::GO_TO);
                    }
                    GoalRefused::NotFinite => {
                        prop_assert!(!finite && g.use_yaw <= 1 && g.kind == GoalRequest::GO_TO);
                    }
                    GoalRefused::TooFar { distance_m: d, limit_m: l } => {
                        prop_assert!(finite && g.use_yaw <= 1 && g.kind == GoalRequest::GO_TO);
                        prop_assert!(d > l && l == limit_m, "{d} m, limit {l} m");
                        prop_assert_eq!(d, distance_m);
                    }
                }
            }
        }
    }
}
