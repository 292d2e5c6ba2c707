//! The pinhole camera model with OpenCV's distortion: projection, its inverse, and checks.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics with OpenCV's radial-tangential distortion `[k1, k2, p1, p2, k3]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    #[serde(default)]
    pub distortion: [f64; 5],
}

impl Intrinsics {
    /// Apply the distortion model to normalized image coordinates.
    pub fn distort(&self, xn: f64, yn: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = xn * xn + yn * yn;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn);
        let yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn;
        (xd, yd)
    }

    /// Pixel of a point in the camera frame; `None` behind the camera.
    pub fn project(&self, p: &Vector3<f64>) -> Option<Vector2<f64>> {
        if p.z <= 1e-9 {
            return None;
        }
        let (xd, yd) = self.distort(p.x / p.z, p.y / p.z);
        Some(Vector2::new(self.fx * xd + self.cx, self.fy * yd + self.cy))
    }

    /// Normalized, undistorted coordinates of a pixel; the ray through the pixel is
    /// `(x, y, 1)` in the camera frame. Newton's method on the distortion model, from the
    /// distorted coordinates; `None` where the model cannot be inverted (it folds over there,
    /// or the iteration does not reach the pixel).
    pub fn unproject(&self, u: f64, v: f64) -> Option<Vector2<f64>> {
        let target = Vector2::new((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        if !(target.x.is_finite() && target.y.is_finite()) {
            return None;
        }
        if self.distortion.iter().all(|&k| k == 0.0) {
            return Some(target);
        }
        // Newton converges quadratically: iterate to round-off, accept anything within 1e-4 px.
        let accept = 1e-4 / self.fx.max(self.fy);
        let mut p = target;
        let mut best = f64::INFINITY;
        for _ in 0..30 {
            let (dx, dy) = self.distort(p.x, p.y);
            let residual = Vector2::new(dx, dy) - target;
            let jacobian = self.distortion_jacobian(p.x, p.y);
            // A non-positive determinant means the model folds over: no unique ray.
            if jacobian.determinant() <= 0.0 {
                return None;
            }
            best = residual.amax();
            if best < 1e-13 {
                return Some(p);
            }
            p -= jacobian.try_inverse()? * residual;
            if !(p.x.is_finite() && p.y.is_finite()) {
                return None;
            }
        }
        (best < accept).then_some(p)
    }

    /// ∂(distorted)/∂(undistorted) at normalized coordinates `(x, y)`.
    fn distortion_jacobian(&self, x: f64, y: f64) -> nalgebra::Matrix2<f64> {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let d_radial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2); // ∂radial/∂(r²)
        let cross = 2.0 * x * y * d_radial + 2.0 * p1 * x + 2.0 * p2 * y;
        nalgebra::Matrix2::new(
            radial + 2.0 * x * x * d_radial + 2.0 * p1 * y + 6.0 * p2 * x,
            cross,
            cross,
            radial + 2.0 * y * y * d_radial + 6.0 * p1 * y + 2.0 * p2 * x,
        )
    }

    /// Every problem with these intrinsics, keys under `key_prefix`: sizes 1..=8192, finite
    /// positive focal lengths, the principal point inside the image, a distortion model that
    /// can be inverted over the whole image.
    pub fn problems(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = crate::problems::Problems::new(key_prefix);
        for (name, v) in [("width", self.width), ("height", self.height)] {
            p.check(name, (1..=8192).contains(&v), format!("{v} is outside 1..=8192 pixels"));
        }
        for (name, v) in [("fx", self.fx), ("fy", self.fy)] {
            p.check(name, v.is_finite() && v > 0.0, "focal length must be a positive number");
        }
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        p.check("cx", self.cx.is_finite() && (0.0..=w).contains(&self.cx), "must lie in 0..=width");
        p.check(
            "cy",
            self.cy.is_finite() && (0.0..=h).contains(&self.cy),
            "must lie in 0..=height",
        );
        if p.finite("distortion", &self.distortion) && p.is_empty() {
            let border = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h), (w / 2.0, 0.0), (0.0, h / 2.0)];
            let invertible = border.iter().all(|&(u, v)| self.unproject(u, v).is_some());
            // It depends on the focal lengths and principal point too: the message names them.
            let Intrinsics { fx, fy, cx, cy, .. } = *self;
            p.check(
                "distortion",
                invertible,
                format!(
                    "cannot be inverted over the image (folds over) with fx = {fx}, fy = {fy}, \
                     cx = {cx}, cy = {cy}"
                ),
            );
        }
        p.into_vec()
    }
}
