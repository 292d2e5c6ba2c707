//! The goals the robot pursues, in order: the configured route, then goals received on
//! `dsloc/goal`. The planner turns the current goal into the next move from each fused pose.

use crate::config::RouteParams;
use crate::moves::parse_move;
use crate::planner::{next_move, Plan, PlannerParams};
use dsloc_hal::{Move, Pose2};
use std::collections::VecDeque;

/// One goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// Reach a pose of the map frame; its heading too when `use_heading`.
    Pose { pose: Pose2, use_heading: bool },
    /// Make one fixed move (open loop, still only on a trusted localization).
    Move(Move),
}

/// The queue of goals.
#[derive(Debug, Clone, Default)]
pub struct Mission {
    goals: VecDeque<Goal>,
    /// The route again, when it repeats.
    patrol: Option<Vec<Goal>>,
}

/// What the mission asks for next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    Move(Move),
    /// No goal left.
    Done,
}

impl Mission {
    /// The route of the configuration (moves that do not parse are skipped: the configuration
    /// check reports them).
    pub fn from_route(route: &RouteParams) -> Mission {
        let mut goals: VecDeque<Goal> = route
            .waypoints
            .iter()
            .map(|w| {
                let (pose, use_heading) = w.goal();
                Goal::Pose { pose, use_heading }
            })
            .collect();
        goals.extend(route.moves.iter().filter_map(|m| parse_move(m).ok()).map(Goal::Move));
        let patrol = (route.repeat && !goals.is_empty()).then(|| goals.iter().copied().collect());
        Mission { goals, patrol }
    }

    pub fn push(&mut self, goal: Goal) {
        self.goals.push_back(goal);
    }

    /// Drop every goal (a patrol too).
    pub fn cancel(&mut self) {
        self.goals.clear();
        self.patrol = None;
    }

    /// The goal being pursued.
    pub fn current(&self) -> Option<&Goal> {
        self.goals.front()
    }

    /// Goals after the current one.
    pub fn queued(&self) -> usize {
        self.goals.len().saturating_sub(1)
    }

    /// The next move from `pose`; reached goals are dropped (with `reached` told of each), a
    /// fixed move is dropped once handed out.
    pub fn next(
        &mut self,
        pose: &Pose2,
        params: &PlannerParams,
        mut reached: impl FnMut(&Goal),
    ) -> Next {
        // A patrol starts over; a round that needs no move at all ends it (nothing to do).
        let mut rounds = 0;
        loop {
            if let Some(mv) = self.next_of_queue(pose, params, &mut reached) {
                return Next::Move(mv);
            }
            match &self.patrol {
                Some(route) if rounds == 0 => self.goals.extend(route.iter().copied()),
                _ => return Next::Done,
            }
            rounds += 1;
        }
    }

    fn next_of_queue(
        &mut self,
        pose: &Pose2,
        params: &PlannerParams,
        reached: &mut impl FnMut(&Goal),
    ) -> Option<Move> {
        while let Some(goal) = self.goals.front().copied() {
            match goal {
                Goal::Move(mv) => {
                    self.goals.pop_front();
                    return Some(mv);
                }
                Goal::Pose { pose: target, use_heading } => {
                    // Without a heading the current one is as good as any.
                    let theta = if use_heading { target.theta_rad } else { pose.theta_rad };
                    let target = Pose2::new(target.z_mm, target.y_mm, theta);
                    match next_move(pose, &target, params) {
                        Plan::Move(mv) => return Some(mv),
                        Plan::Arrived => {
                            reached(&goal);
                            self.goals.pop_front();
                        }
                    }
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daemon::Waypoint;

    #[test]
    fn waypoints_then_moves_in_order_and_reached_goals_drop() {
        let route = RouteParams {
            waypoints: vec![Waypoint { z_mm: 600.0, y_mm: 0.0, theta_deg: None }],
            moves: vec!["R20".into()],
            repeat: false,
        };
        let mut m = Mission::from_route(&route);
        let p = PlannerParams::default();
        let mut reached = 0;
        assert_eq!(
            m.next(&Pose2::default(), &p, |_| reached += 1),
            Next::Move(Move::Translate { mm: 600.0 })
        );
        let there = Pose2::new(590.0, 3.0, 0.01);
        let rotate = m.next(&there, &p, |_| reached += 1);
        assert_eq!(rotate, Next::Move(Move::Rotate { rad: 20f64.to_radians() }));
        assert_eq!(reached, 1);
        assert_eq!(m.next(&there, &p, |_| reached += 1), Next::Done);
    }

    #[test]
    fn a_patrol_starts_over() {
        let route = RouteParams {
            waypoints: vec![],
            moves: vec!["T500".into(), "R-30".into()],
            repeat: true,
        };
        let mut m = Mission::from_route(&route);
        let p = PlannerParams::default();
        let moves: Vec<Next> = (0..5).map(|_| m.next(&Pose2::default(), &p, |_| {})).collect();
        assert_eq!(moves[0], moves[2]);
        assert_eq!(moves[1], moves[3]);
        assert_eq!(moves[4], Next::Move(Move::Translate { mm: 500.0 }));
        m.cancel();
        assert_eq!(m.next(&Pose2::default(), &p, |_| {}), Next::Done);
    }

    #[test]
    fn a_heading_goal_turns_at_the_end_and_cancel_empties() {
        let mut m = Mission::default();
        m.push(Goal::Pose { pose: Pose2::new(0.0, 0.0, 90f64.to_radians()), use_heading: true });
        let p = PlannerParams::default();
        match m.next(&Pose2::default(), &p, |_| {}) {
            Next::Move(Move::Rotate { rad }) => assert!((rad.to_degrees() - 40.0).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
        m.cancel();
        assert_eq!(m.next(&Pose2::default(), &p, |_| {}), Next::Done);
    }
}
