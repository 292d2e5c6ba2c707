//! Planes through 3-D points: the total least-squares fit (the points' principal axes) and a
//! robust fit that trims the points far from the plane.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// A plane `normal · X = distance_mm` (unit normal, `distance_mm >= 0`) fitted to points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PlaneFit {
    /// Unit normal.
    pub(crate) normal: Vector3<f64>,
    /// Distance of the plane from the origin (the camera centre), mm.
    pub(crate) distance_mm: f64,
    /// RMS distance of the points from their best line, mm: near zero when the points are
    /// (nearly) collinear and the plane through them is not determined.
    pub(crate) line_spread_mm: f64,
}

impl PlaneFit {
    /// Signed distance of `p` from the plane, mm.
    pub(crate) fn residual(&self, p: &Vector3<f64>) -> f64 {
        self.normal.dot(p) - self.distance_mm
    }

    /// RMS distance of `points` from the plane, mm (0 for none).
    pub(crate) fn rms(&self, points: &[Vector3<f64>]) -> f64 {
        if points.is_empty() {
            return 0.0;
        }
        let sum: f64 = points.iter().map(|p| self.residual(p).powi(2)).sum();
        (sum / points.len() as f64).sqrt()
    }
}

/// The total least-squares plane through `points`: through their centroid, normal along the
/// direction of least spread. `None` for fewer than three points.
pub(crate) fn fit_plane(points: &[Vector3<f64>]) -> Option<PlaneFit> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let centroid = points.iter().sum::<Vector3<f64>>() / n;
    let cov = points.iter().fold(Matrix3::zeros(), |acc, p| {
        let d = p - centroid;
        acc + d * d.transpose()
    }) / n;
    let eig = SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let [least, middle, _] = order;
    let normal = eig.eigenvectors.column(least).into_owned().try_normalize(1e-12)?;
    let spread = (eig.eigenvalues[least].max(0.0) + eig.eigenvalues[middle].max(0.0)).sqrt();
    let d = normal.dot(&centroid);
    let (normal, d) = if d < 0.0 { (-normal, -d) } else { (normal, d) };
    Some(PlaneFit { normal, distance_mm: d, line_spread_mm: spread })
}

/// [`fit_plane`] made robust: refit on the points within `k` robust standard deviations
/// (1.4826 × the median absolute residual, at least `floor_mm`) of the last fit, a few times.
/// Returns the fit and which points it kept.
pub(crate) fn fit_plane_trimmed(
    points: &[Vector3<f64>],
    k: f64,
    floor_mm: f64,
) -> Option<(PlaneFit, Vec<bool>)> {
    let mut fit = fit_plane(points)?;
    let mut keep = vec![true; points.len()];
    for _ in 0..5 {
        let abs: Vec<f64> = points.iter().map(|p| fit.residual(p).abs()).collect();
        // NaN for no points: the floor holds.
        let mad = crate::stats::median(&abs);
        let limit = (k * 1.4826 * mad).max(floor_mm);
        let next: Vec<bool> = points.iter().map(|p| fit.residual(p).abs() <= limit).collect();
        let kept: Vec<Vector3<f64>> =
            points.iter().zip(&next).filter(|(_, &k)| k).map(|(p, _)| *p).collect();
        let Some(refit) = fit_plane(&kept) else { break };
        let done = next == keep;
        (fit, keep) = (refit, next);
        if done {
            break;
        }
    }
    Some((fit, keep))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane_points() -> Vec<Vector3<f64>> {
        // Two lines on the plane y = 150 (normal +y), 200 mm apart in depth.
        let mut pts = Vec::new();
        for i in 0..50 {
            let x = -200.0 + 8.0 * f64::from(i);
            pts.push(Vector3::new(x, 150.0, 600.0 + 0.1 * x));
            pts.push(Vector3::new(x, 150.0, 800.0 - 0.2 * x));
        }
        pts
    }

    #[test]
    fn fits_two_lines_on_a_plane_and_points_its_normal_away_from_the_origin() {
        let fit = fit_plane(&plane_points()).unwrap();
        assert!((fit.normal - Vector3::y()).norm() < 1e-9, "{fit:?}");
        assert!((fit.distance_mm - 150.0).abs() < 1e-9);
        assert!(fit.line_spread_mm > 50.0);
    }

    #[test]
    fn collinear_points_have_no_spread() {
        let pts: Vec<_> = (0..20).map(|i| Vector3::new(f64::from(i), 1.0, 2.0)).collect();
        assert!(fit_plane(&pts).unwrap().line_spread_mm < 1e-6);
        assert!(fit_plane(&pts[..2]).is_none());
    }

    #[test]
    fn the_trimmed_fit_ignores_gross_outliers() {
        let mut pts = plane_points();
        pts.extend((0..8).map(|i| Vector3::new(f64::from(i) * 10.0, 250.0, 700.0)));
        let (fit, keep) = fit_plane_trimmed(&pts, 3.0, 0.1).unwrap();
        assert!((fit.normal - Vector3::y()).norm() < 1e-6, "{fit:?}");
        assert_eq!(keep.iter().filter(|k| !**k).count(), 8);
    }
}
