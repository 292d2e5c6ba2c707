//! The uncertainty U of a TrICP estimate (paper, Table 1): how little the evidence of the laser
//! is to be trusted, from the number of corners in view and the length x of the overlap.
//!
//! | corners | U                                                  |
//! |---------|----------------------------------------------------|
//! | 0       | 0.8                                                |
//! | 1       | 0.5                                                |
//! | ≥ 2     | (L − x)/L · 0.5 when x ≤ L/2, else 0.2; L = 200 mm |
//!
//! As written, the table jumps from 0.25 (x = L/2) down to 0.2 just past L/2; it is kept as
//! the paper has it.

use dsloc_hal::problems::Problems;
use serde::{Deserialize, Serialize};

use super::tricp::IcpEstimate;

/// Table 1 (`[laser.uncertainty]` in the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintyTable {
    /// U when the current profile shows no corner. Default 0.8.
    pub no_corner: f64,
    /// U when it shows exactly one corner. Default 0.5.
    pub one_corner: f64,
    /// L, mm: the overlap length scale for two or more corners. Default 200 mm.
    pub overlap_scale_mm: f64,
    /// With two or more corners and x ≤ L/2, U = (L − x)/L · this. Default 0.5.
    pub half_overlap_factor: f64,
    /// With two or more corners and x > L/2, U = this. Default 0.2.
    pub well_overlapped: f64,
    /// U when the estimate is no evidence at all (not converged, or degenerate). Default 1.0.
    pub no_evidence: f64,
}

impl Default for UncertaintyTable {
    fn default() -> Self {
        UncertaintyTable {
            no_corner: 0.8,
            one_corner: 0.5,
            overlap_scale_mm: 200.0,
            half_overlap_factor: 0.5,
            well_overlapped: 0.2,
            no_evidence: 1.0,
        }
    }
}

impl UncertaintyTable {
    /// Problems of this table, each as (full key path, reason); empty when usable.
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        p.check("no_corner", unit(self.no_corner), "must be in [0, 1]");
        p.check("one_corner", unit(self.one_corner), "must be in [0, 1]");
        let l = self.overlap_scale_mm;
        p.check("overlap_scale_mm", l > 0.0 && l.is_finite(), "must be > 0");
        let f = self.half_overlap_factor;
        p.check("half_overlap_factor", unit(f), "must be in [0, 1]");
        p.check("well_overlapped", unit(self.well_overlapped), "must be in [0, 1]");
        p.check("no_evidence", unit(self.no_evidence), "must be in [0, 1]");
        p.into_vec()
    }
}

/// U for an estimate: [`icp_uncertainty_of`] its corners and overlap length, or
/// `no_evidence` when it did not converge or leaves a direction unobservable.
pub fn icp_uncertainty(table: &UncertaintyTable, estimate: &IcpEstimate) -> f64 {
    if !estimate.converged || estimate.degeneracy.is_degenerate() {
        return table.no_evidence;
    }
    icp_uncertainty_of(table, estimate.corner_count, estimate.overlap_length_mm)
}

/// Table 1: U for `corners` corners in view and an overlap `overlap_length_mm` (x) long.
/// A negative or NaN x counts as no overlap.
pub fn icp_uncertainty_of(table: &UncertaintyTable, corners: usize, overlap_length_mm: f64) -> f64 {
    match corners {
        0 => table.no_corner,
        1 => table.one_corner,
        _ => {
            let l = table.overlap_scale_mm;
            let x = overlap_length_mm.max(0.0);
            if x > l / 2.0 {
                table.well_overlapped
            } else {
                (l - x) / l * table.half_overlap_factor
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laser::tricp::Degeneracy;
    use dsloc_hal::Pose2;

    fn estimate(corners: usize, x: f64) -> IcpEstimate {
        IcpEstimate {
            motion: Pose2::default(),
            overlap_ratio: 0.8,
            overlap_length_mm: x,
            trimmed_mse_mm2: 1.0,
            iterations: 5,
            converged: true,
            kept_pairs: 100,
            corner_count: corners,
            observability: 0.5,
            degeneracy: Degeneracy::WellConstrained,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn rows_of_table_1() {
        let t = UncertaintyTable::default();
        // 0 and 1 corners: constants, whatever the overlap.
        assert!(close(icp_uncertainty_of(&t, 0, 0.0), 0.8));
        assert!(close(icp_uncertainty_of(&t, 0, 500.0), 0.8));
        assert!(close(icp_uncertainty_of(&t, 1, 50.0), 0.5));
        assert!(close(icp_uncertainty_of(&t, 1, 500.0), 0.5));
        // ≥ 2 corners, x ≤ L/2 = 100: (200 − x)/200 · 0.5.
        assert!(close(icp_uncertainty_of(&t, 2, 0.0), 0.5));
        assert!(close(icp_uncertainty_of(&t, 2, 40.0), 0.4)); // 160/200 · 0.5
        assert!(close(icp_uncertainty_of(&t, 3, 80.0), 0.3)); // 120/200 · 0.5
        assert!(close(icp_uncertainty_of(&t, 2, 100.0), 0.25)); // the top of the jump
                                                                // x > L/2: 0.2.
        assert!(close(icp_uncertainty_of(&t, 2, 100.001), 0.2));
        assert!(close(icp_uncertainty_of(&t, 5, 1500.0), 0.2));
        assert!(close(icp_uncertainty_of(&t, 2, -5.0), 0.5));
    }

    #[test]
    fn estimates_map_through_the_table_or_to_no_evidence() {
        let t = UncertaintyTable::default();
        assert!(close(icp_uncertainty(&t, &estimate(2, 40.0)), 0.4));
        assert!(close(icp_uncertainty(&t, &estimate(1, 40.0)), 0.5));
        let mut e = estimate(3, 900.0);
        assert!(close(icp_uncertainty(&t, &e), 0.2));
        e.converged = false;
        assert!(close(icp_uncertainty(&t, &e), 1.0));
        let mut e = estimate(3, 900.0);
        e.degeneracy = Degeneracy::Unobservable { direction: [0.0, 1.0, 0.0] };
        assert!(close(icp_uncertainty(&t, &e), 1.0));
    }

    #[test]
    fn validation_names_bad_keys() {
        assert!(UncertaintyTable::default().validate("laser.uncertainty").is_empty());
        let t = UncertaintyTable { one_corner: 1.5, overlap_scale_mm: 0.0, ..Default::default() };
        let keys: Vec<String> = t.validate("laser.uncertainty").into_iter().map(|k| k.0).collect();
        assert_eq!(keys, ["laser.uncertainty.one_corner", "laser.uncertainty.overlap_scale_mm"]);
    }
}
