//! The one round of outlier rejection the calibrations share: a view whose error is far above
//! the median of all views' errors is left out (named, with its error), and the calibration is
//! made again without it. Every procedure reports the views it left out as [`RejectedView`]s.

use crate::stats::median;

/// A view (an image, or a pair of images of one name) left out, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct RejectedView {
    /// The view's file name.
    pub name: String,
    /// Why it was left out, naming the file.
    pub reason: String,
}

/// When a view is an outlier, and how many views a calibration needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OutlierRule {
    /// A view whose error exceeds this many times the median is an outlier...
    pub(crate) factor: f64,
    /// ... unless its error is below this floor (px or mm, as the errors are).
    pub(crate) floor: f64,
    /// Fewest views left after the rejection.
    pub(crate) min_views: usize,
}

impl OutlierRule {
    /// The error above which a view is an outlier: `factor` × the median of `errors`, at
    /// least `floor`.
    pub(crate) fn limit(&self, errors: &[f64]) -> f64 {
        (self.factor * median(errors)).max(self.floor)
    }
}

/// Which of the views `names` to keep: all but those whose error (`errors`, in the same order)
/// is above `limit`; each one left out is added to `rejected` with `reason(error)`.
pub(crate) fn flag_outliers(
    names: &[&str],
    errors: &[f64],
    limit: f64,
    reason: impl Fn(f64) -> String,
    rejected: &mut Vec<RejectedView>,
) -> Vec<bool> {
    let mut keep = vec![true; names.len()];
    for ((k, e), name) in keep.iter_mut().zip(errors).zip(names) {
        if *e > limit {
            *k = false;
            rejected.push(RejectedView { name: name.to_string(), reason: reason(*e) });
        }
    }
    keep
}

/// The items whose flag in `keep` is set.
pub(crate) fn kept<'a, T>(items: &'a [T], keep: &'a [bool]) -> impl Iterator<Item = &'a T> {
    items.iter().zip(keep).filter(|(_, &k)| k).map(|(item, _)| item)
}

/// `solve` on all the views `names`, then, when some of them are outliers by their RMS errors
/// (px, from `errors_px`), once more on the others: the solution and which views it kept.
/// Fewer than `rule.min_views` views, before or after, is `too_few(usable, rejected)`.
pub(crate) fn solve_without_outliers<S, E>(
    names: &[&str],
    rule: &OutlierRule,
    solve: impl Fn(&[bool]) -> Result<S, E>,
    errors_px: impl Fn(&S) -> Vec<f64>,
    too_few: impl Fn(usize, usize) -> E,
    rejected: &mut Vec<RejectedView>,
) -> Result<(S, Vec<bool>), E> {
    if names.len() < rule.min_views {
        return Err(too_few(names.len(), rejected.len()));
    }
    let solution = solve(&vec![true; names.len()])?;
    let errors = errors_px(&solution);
    let limit = rule.limit(&errors);
    let reason = |e: f64| format!("outlier: RMS error {e:.3} px above {limit:.3} px");
    let keep = flag_outliers(names, &errors, limit, reason, rejected);
    if keep.iter().all(|&k| k) {
        return Ok((solution, keep));
    }
    let usable = keep.iter().filter(|&&k| k).count();
    if usable < rule.min_views {
        return Err(too_few(usable, rejected.len()));
    }
    Ok((solve(&keep)?, keep))
}
