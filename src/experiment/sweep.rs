//! A sweep: one setting varied over levels, every method on every move of every trial at
//! each level. Its CSV has a row per (level, trial, move, method); its summary a row per
//! (level, method), in the paper's terms: the mean and standard deviation of the error
//! (estimate − truth) over the moves the method estimated.

use super::methods::{Method, MethodEstimate};
use super::plot::{Figure, PlotPanel, PlotPoint, Series};
use super::stats::{step_error, MeanSd};
use super::table::{cell, Table};
use super::walk::{Run, StepRecord};
use crate::stats::quantile;
use dsloc_hal::Pose2;

/// One method's result on one move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepRow {
    pub level: f64,
    pub trial: usize,
    pub seed: u64,
    pub step: usize,
    pub truth: Pose2,
    pub method: Method,
    pub estimated: bool,
    /// Error of the motion the robot moves on: the estimate, or the odometry without one.
    pub error: [f64; 3],
    pub uncertainty: f64,
    /// Laser profile points matched and the overlapping points TrICP kept (0 without).
    pub profile_points: usize,
    pub overlap_points: usize,
    /// SIFT features per image, and the matched features (inliers) of the move.
    pub features: f64,
    pub inliers: usize,
}

/// What a move gave one method, for its row.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MoveFacts {
    pub profile_points: usize,
    pub overlap_points: usize,
    pub features: f64,
    pub inliers: usize,
}

/// Which quantity a level is plotted against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Abscissa {
    OverlapPoints,
    Inliers,
}

/// The rows of a sweep and how to read them.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The CSV column of the level, e.g. `profile_share`.
    pub level_name: &'static str,
    pub abscissa: Abscissa,
    pub rows: Vec<SweepRow>,
}

/// The CSV header of every sweep after its level column.
pub const SWEEP_COLUMNS: [&str; 15] = [
    "trial",
    "seed",
    "step",
    "truth_tz_mm",
    "truth_theta_deg",
    "method",
    "estimated",
    "err_tz_mm",
    "err_ty_mm",
    "err_theta_deg",
    "uncertainty",
    "profile_points",
    "overlap_points",
    "features",
    "inliers",
];

impl SweepRow {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        level: f64,
        (trial, seed, step): (usize, u64, usize),
        truth: Pose2,
        odometry: Pose2,
        method: Method,
        estimate: MethodEstimate,
        facts: MoveFacts,
    ) -> SweepRow {
        SweepRow {
            level,
            trial,
            seed,
            step,
            truth,
            method,
            estimated: estimate.motion.is_some(),
            error: step_error(&estimate.used(odometry), &truth),
            uncertainty: estimate.uncertainty,
            profile_points: facts.profile_points,
            overlap_points: facts.overlap_points,
            features: facts.features,
            inliers: facts.inliers,
        }
    }
}

/// One (level, method) of the summary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SummaryRow {
    pub level: f64,
    pub method: Method,
    /// Mean overlapping points or matched features at this level.
    pub x: f64,
    pub steps: usize,
    pub estimated: usize,
    /// Signed errors over the estimated moves: Tz, Ty mm, θ °.
    pub tz: MeanSd,
    pub ty: MeanSd,
    pub theta: MeanSd,
    /// |Tz| error median and 90th percentile over the estimated moves, mm.
    pub abs_tz_p50: f64,
    pub abs_tz_p90: f64,
    /// Mean |error| over every move (the odometry's where no estimate): Tz mm, θ °.
    pub robot_abs_tz: f64,
    pub robot_abs_theta: f64,
    pub mean_uncertainty: f64,
}

impl Sweep {
    /// The levels in order of first appearance, and the methods in each.
    fn groups(&self) -> Vec<(f64, Method)> {
        let mut out: Vec<(f64, Method)> = Vec::new();
        for r in &self.rows {
            if !out.iter().any(|&(l, m)| l == r.level && m == r.method) {
                out.push((r.level, r.method));
            }
        }
        out
    }

    pub fn summary(&self) -> Vec<SummaryRow> {
        self.groups().into_iter().map(|(level, method)| self.summarize(level, method)).collect()
    }

    fn summarize(&self, level: f64, method: Method) -> SummaryRow {
        let rows: Vec<&SweepRow> =
            self.rows.iter().filter(|r| r.level == level && r.method == method).collect();
        let est: Vec<&&SweepRow> = rows.iter().filter(|r| r.estimated).collect();
        let axis = |k: usize| MeanSd::of(&est.iter().map(|r| r.error[k]).collect::<Vec<_>>());
        let abs_tz: Vec<f64> = est.iter().map(|r| r.error[0].abs()).collect();
        let mean = |f: &dyn Fn(&SweepRow) -> f64| {
            MeanSd::of(&rows.iter().map(|r| f(r)).collect::<Vec<_>>()).mean
        };
        let x = match self.abscissa {
            Abscissa::OverlapPoints => mean(&|r| r.overlap_points as f64),
            Abscissa::Inliers => mean(&|r| r.inliers as f64),
        };
        SummaryRow {
            level,
            method,
            x,
            steps: rows.len(),
            estimated: est.len(),
            tz: axis(0),
            ty: axis(1),
            theta: axis(2),
            abs_tz_p50: quantile(&abs_tz, 0.5),
            abs_tz_p90: quantile(&abs_tz, 0.9),
            robot_abs_tz: mean(&|r| r.error[0].abs()),
            robot_abs_theta: mean(&|r| r.error[2].abs()),
            mean_uncertainty: mean(&|r| r.uncertainty),
        }
    }

    pub fn csv(&self) -> Table {
        let header: Vec<&str> = std::iter::once(self.level_name).chain(SWEEP_COLUMNS).collect();
        let mut t = Table::new(&header);
        for r in &self.rows {
            t.push(vec![
                format!("{}", r.level),
                r.trial.to_string(),
                r.seed.to_string(),
                r.step.to_string(),
                cell(r.truth.z_mm, 1),
                cell(r.truth.theta_rad.to_degrees(), 2),
                r.method.key().to_string(),
                u8::from(r.estimated).to_string(),
                cell(r.error[0], 4),
                cell(r.error[1], 4),
                cell(r.error[2], 5),
                cell(r.uncertainty, 4),
                r.profile_points.to_string(),
                r.overlap_points.to_string(),
                cell(r.features, 1),
                r.inliers.to_string(),
            ]);
        }
        t
    }

    /// The summary as a table: `level | method | x | steps | estimated | …`.
    pub fn summary_table(&self) -> Table {
        let x = match self.abscissa {
            Abscissa::OverlapPoints => "overlap points",
            Abscissa::Inliers => "matched features",
        };
        let mut t = Table::new(&[
            self.level_name,
            "method",
            x,
            "steps",
            "estimated",
            "Tz err mm",
            "Tz sd",
            "Ty err mm",
            "Ty sd",
            "θ err °",
            "θ sd",
            "|Tz| p50",
            "|Tz| p90",
            "robot |Tz| mm",
            "robot |θ| °",
            "mean U",
        ]);
        for s in self.summary() {
            t.push(vec![
                format!("{}", s.level),
                s.method.key().to_string(),
                cell(s.x, 1),
                s.steps.to_string(),
                s.estimated.to_string(),
                cell(s.tz.mean, 3),
                cell(s.tz.sd, 3),
                cell(s.ty.mean, 3),
                cell(s.ty.sd, 3),
                cell(s.theta.mean, 4),
                cell(s.theta.sd, 4),
                cell(s.abs_tz_p50, 3),
                cell(s.abs_tz_p90, 3),
                cell(s.robot_abs_tz, 3),
                cell(s.robot_abs_theta, 4),
                cell(s.mean_uncertainty, 3),
            ]);
        }
        t
    }

    /// Tz error, θ error (mean ± σ over the estimated moves), mean |Tz| error over every move
    /// (the odometry's where no estimate) and mean U against x, a curve per method.
    pub fn figure(&self, methods: &[Method]) -> Figure {
        let summary = self.summary();
        let curve = |m: Method, f: &dyn Fn(&SummaryRow) -> (f64, f64)| Series {
            name: m.title().to_string(),
            rgb: colour(m),
            points: summary
                .iter()
                .filter(|s| s.method == m)
                .map(|s| {
                    let (y, spread) = f(s);
                    PlotPoint { x: s.x, y, spread }
                })
                .collect(),
        };
        let panel = |title: &str, y_label: &str, f: &dyn Fn(&SummaryRow) -> (f64, f64)| PlotPanel {
            title: title.to_string(),
            y_label: y_label.to_string(),
            series: methods.iter().map(|&m| curve(m, f)).collect(),
        };
        let x_label = match self.abscissa {
            Abscissa::OverlapPoints => "overlapping laser points (mean per move)",
            Abscissa::Inliers => "matched SIFT features (mean per move)",
        };
        Figure {
            x_label: x_label.to_string(),
            panels: vec![
                panel("Tz error (mean ± σ)", "Tz error (mm)", &|s| (s.tz.mean, s.tz.sd)),
                panel("θ error (mean ± σ)", "θ error (°)", &|s| (s.theta.mean, s.theta.sd)),
                panel("|Tz| error, every move", "mean |Tz error| (mm)", &|s| (s.robot_abs_tz, 0.0)),
                panel("uncertainty", "mean U", &|s| (s.mean_uncertainty, 0.0)),
            ],
        }
    }
}

fn colour(m: Method) -> [u8; 3] {
    match m {
        Method::Tricp => [0, 90, 200],
        Method::Sift => [0, 150, 60],
        Method::Fusion => [210, 30, 30],
    }
}

/// One trial's walk at one level, as rows.
#[derive(Debug, Clone, Copy)]
pub struct TrialRecords<'a> {
    pub level: f64,
    pub trial: usize,
    pub seed: u64,
    pub records: &'a [StepRecord],
    /// The walk's localizers.
    pub runs: &'a [Run],
}

impl Sweep {
    /// A row per move and run among `picked` (indices into the trial's runs); the move's
    /// laser facts are the first picked laser's, its vision facts the first picked vision's.
    pub fn add_trial(&mut self, trial: TrialRecords<'_>, picked: &[usize]) {
        for (step, record) in trial.records.iter().enumerate() {
            let of = |k: &usize| record.runs.get(*k);
            let laser = picked.iter().filter_map(of).find_map(|r| r.laser);
            let vision = picked.iter().filter_map(of).find_map(|r| r.vision).unwrap_or_default();
            let facts = MoveFacts {
                profile_points: laser.map_or(0, |l| l.points),
                overlap_points: laser.map_or(0, |l| l.overlap_points),
                features: vision.features,
                inliers: vision.inliers,
            };
            for &k in picked {
                let (Some(run), Some(outcome)) = (trial.runs.get(k), record.runs.get(k)) else {
                    continue;
                };
                let estimate = MethodEstimate {
                    motion: outcome.accepted.then_some(outcome.moved),
                    uncertainty: outcome.uncertainty,
                };
                self.rows.push(SweepRow::new(
                    trial.level,
                    (trial.trial, trial.seed, step),
                    record.truth,
                    outcome.moved,
                    run.method,
                    estimate,
                    facts,
                ));
            }
        }
    }
}
