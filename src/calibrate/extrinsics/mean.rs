//! A robust mean of camera-to-robot transforms estimated from several images.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// The median of `v` (`NaN` when empty).
fn median(v: Vec<f64>) -> f64 {
    crate::stats::median(&v)
}

/// Median position per axis; the rotation averaged (normalized quaternion sum) over the
/// estimates within 3 median deviations (at least 0.05°) of the medoid, so that an outlier
/// neither moves the result nor needs a hand-set threshold.
pub(crate) fn robust_mean(isos: &[Isometry3<f64>]) -> Isometry3<f64> {
    let position = Vector3::new(
        median(isos.iter().map(|i| i.translation.x).collect()),
        median(isos.iter().map(|i| i.translation.y).collect()),
        median(isos.iter().map(|i| i.translation.z).collect()),
    );
    let rotations: Vec<UnitQuaternion<f64>> = isos.iter().map(|i| i.rotation).collect();
    let cost = |r: &UnitQuaternion<f64>| rotations.iter().map(|o| r.angle_to(o)).sum::<f64>();
    let medoid = rotations
        .iter()
        .copied()
        .min_by(|a, b| cost(a).total_cmp(&cost(b)))
        .unwrap_or_else(UnitQuaternion::identity);
    let deviation = median(rotations.iter().map(|r| r.angle_to(&medoid)).collect());
    let gate = (3.0 * deviation).max(0.05f64.to_radians());
    let mut sum = Quaternion::new(0.0, 0.0, 0.0, 0.0);
    for r in rotations.iter().filter(|r| r.angle_to(&medoid) <= gate) {
        let q = r.into_inner();
        // q and −q are one rotation: add them on the medoid's side.
        sum += if q.dot(&medoid.into_inner()) < 0.0 { -q } else { q };
    }
    let rotation = if sum.norm() > 0.0 { UnitQuaternion::from_quaternion(sum) } else { medoid };
    Isometry3::from_parts(Translation3::from(position), rotation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_outlier_moves_neither_position_nor_rotation() {
        let at = |x: f64, deg: f64| {
            Isometry3::from_parts(
                Translation3::new(x, 0.0, 0.0),
                UnitQuaternion::from_euler_angles(0.0, 0.0, deg.to_radians()),
            )
        };
        let isos = [at(10.0, 5.0), at(10.2, 5.01), at(9.8, 4.99), at(10.1, 5.0), at(60.0, 30.0)];
        let mean = robust_mean(&isos);
        assert!((mean.translation.x - 10.1).abs() < 1e-9, "{mean}");
        assert!((mean.rotation.angle() - 5f64.to_radians()).abs() < 0.01f64.to_radians());
        assert!(median(vec![]).is_nan());
        assert_eq!(median(vec![3.0, 1.0]), 2.0);
    }
}
