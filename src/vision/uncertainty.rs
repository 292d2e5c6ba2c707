//! The uncertainty U of a SIFT estimate (paper, Table 2), by the number of matched features.
//!
//! | matched features | ≤ 3 | ≤ 7 | ≤ 12 | ≤ 17 | ≤ 22 | > 22 |
//! |------------------|-----|-----|------|------|------|------|
//! | U                | 0.9 | 0.8 | 0.6  | 0.5  | 0.4  | 0.2  |
//!
//! The count is of the inliers, the matches that agree with the estimated motion: a match the
//! motion contradicts was never a matched feature, and repeated texture can give many of those.

use super::egomotion::SiftEstimate;
use dsloc_hal::problems::Problems;
use serde::{Deserialize, Serialize};

/// One row of Table 2: up to `max_features` matched features, U = `uncertainty`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiftBand {
    pub max_features: u32,
    pub uncertainty: f64,
}

/// Table 2 (`[vision.uncertainty]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SiftUncertaintyTable {
    /// Rows in increasing `max_features`; the first row that holds the count gives U.
    pub bands: Vec<SiftBand>,
    /// U for more features than the last row.
    pub above: f64,
    /// U when there is no estimate at all.
    pub no_evidence: f64,
}

impl Default for SiftUncertaintyTable {
    fn default() -> Self {
        let band = |max_features, uncertainty| SiftBand { max_features, uncertainty };
        SiftUncertaintyTable {
            bands: vec![band(3, 0.9), band(7, 0.8), band(12, 0.6), band(17, 0.5), band(22, 0.4)],
            above: 0.2,
            no_evidence: 1.0,
        }
    }
}

impl SiftUncertaintyTable {
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = Problems::new(key_prefix);
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        let increasing = self.bands.windows(2).all(|w| w[0].max_features < w[1].max_features);
        p.check("bands", increasing, "max_features must increase from row to row");
        for (i, b) in self.bands.iter().enumerate() {
            p.check(&format!("bands[{i}].uncertainty"), unit(b.uncertainty), "must be in [0, 1]");
        }
        p.check("above", unit(self.above), "must be in [0, 1]");
        p.check("no_evidence", unit(self.no_evidence), "must be in [0, 1]");
        p.into_vec()
    }

    /// U for `features` matched features.
    pub fn for_count(&self, features: usize) -> f64 {
        self.bands
            .iter()
            .find(|b| features <= b.max_features as usize)
            .map_or(self.above, |b| b.uncertainty)
    }

    /// U of an estimate: by its inlier count.
    pub fn of(&self, estimate: &SiftEstimate) -> f64 {
        self.for_count(estimate.inliers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_2_as_the_paper_has_it() {
        let t = SiftUncertaintyTable::default();
        let u: Vec<f64> =
            [0, 3, 4, 7, 8, 12, 13, 17, 18, 22, 23, 500].iter().map(|&n| t.for_count(n)).collect();
        assert_eq!(u, [0.9, 0.9, 0.8, 0.8, 0.6, 0.6, 0.5, 0.5, 0.4, 0.4, 0.2, 0.2]);
        assert!(t.validate("vision.uncertainty").is_empty());
    }

    #[test]
    fn bad_tables_are_named() {
        let mut t = SiftUncertaintyTable::default();
        t.bands.swap(0, 1);
        t.bands[2].uncertainty = 1.5;
        let keys: Vec<String> = t.validate("u").into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["u.bands", "u.bands[2].uncertainty"]);
    }
}
