//! Unrectified stereo images: what a real pair (distorted lenses, the right camera slightly
//! rotated against the left) would see, so the rectification path can run on generated data.
//!
//! Both images are resampled from a *virtual rectified* pair rendered by [`render_stereo`]:
//! undistorted pinholes with the left camera's orientation, the virtual left at the left camera
//! and the virtual right at the real right camera's centre, with a field of view large enough
//! to hold every ray of both real cameras. Each real pixel takes its ray through the real
//! (distorted) model, turns it into the virtual camera's frame, and samples the virtual image
//! there bilinearly. The sensor noise is rendered into the virtual images and so gets resampled
//! too: it is slightly smoothed (and correlated between neighbours) where pixels fall between
//! virtual pixels.

use super::render::par_each;
use super::stereo::{render_stereo, StereoSimParams};
use super::world::World;
use crate::geometry::{Intrinsics, Pose2, StereoCalibration};
use crate::image::GrayImage;
use nalgebra::{Matrix3, Point3, Vector3};

/// Free pixels kept around the real cameras' rays in the virtual images.
const MARGIN_PX: f64 = 4.0;

/// The virtual rectified pair [`render_unrectified_stereo`] renders for `calib`: distortion-free
/// intrinsics shared by both cameras (focal length the largest real one, so no resolution is
/// lost; size and principal point so that every real border ray lands at least a few pixels
/// inside), no rotation, baseline `[-|c_r|, 0, 0]` and the left camera's mount.
///
/// Fails when either real camera's intrinsics are invalid, when the right camera's centre
/// `c_r = -Rᵀ·T` does not lie on the left camera's +x axis (a rotated baseline cannot be
/// rendered by the rectified renderer), or when the virtual image would be too large.
pub fn virtual_rectified(calib: &StereoCalibration) -> Result<StereoCalibration, String> {
    let mut problems = calib.left.problems("left");
    problems.extend(calib.right.problems("right"));
    if !problems.is_empty() {
        return Err(crate::problems::joined(&problems));
    }
    let c = right_centre(calib);
    let b = c.norm();
    if !(b.is_finite() && c.x > 0.0 && c.y.abs() < 1e-6 * b && c.z.abs() < 1e-6 * b) {
        return Err(format!(
            "the right camera's centre in the left camera frame, -Rᵀ·T = [{}, {}, {}] mm, must \
             lie on the left camera's +x axis (the virtual rectified pair shares its orientation)",
            c.x, c.y, c.z
        ));
    }
    // The extent of all real border rays in normalized virtual coordinates.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (k, rot) in cameras(calib) {
        for (u, v) in border(&k) {
            if let Some(xy) = virtual_xy(&k, &rot, u, v) {
                for i in 0..2 {
                    lo[i] = lo[i].min(xy[i]);
                    hi[i] = hi[i].max(xy[i]);
                }
            }
        }
    }
    let f = [calib.left.fx, calib.left.fy, calib.right.fx, calib.right.fy]
        .into_iter()
        .fold(0.0, f64::max);
    let (cx, cy) = (MARGIN_PX - f * lo[0], MARGIN_PX - f * lo[1]);
    let size = |hi: f64, c: f64| {
        let s = (f * hi + c + MARGIN_PX).ceil() + 1.0;
        if s.is_finite() && (1.0..=8192.0).contains(&s) {
            s as u32
        } else {
            0 // refused by the size check below
        }
    };
    let (width, height) = (size(hi[0], cx), size(hi[1], cy));
    let k = Intrinsics { width, height, fx: f, fy: f, cx, cy, distortion: [0.0; 5] };
    let problems = k.problems("virtual camera");
    if !problems.is_empty() {
        return Err(format!(
            "the real cameras' field of view does not fit a rectified image: {}",
            crate::problems::joined(&problems)
        ));
    }
    Ok(StereoCalibration {
        left: k,
        right: k,
        rotation_right_from_left: [0.0; 3],
        translation_right_from_left_mm: [-b, 0.0, 0.0],
        left_mount: calib.left_mount,
        rectified: true,
    })
}

/// Render what a real, unrectified stereo pair with `calib` (distortion, a small relative
/// rotation) would see at `pose`, reproducible from `params.seed` and `seq`. Pixels whose ray
/// the distortion model cannot give are black. Fails as [`virtual_rectified`] does.
pub fn render_unrectified_stereo(
    world: &World,
    calib: &StereoCalibration,
    params: &StereoSimParams,
    pose: &Pose2,
    seq: u64,
) -> Result<(GrayImage, GrayImage), String> {
    let virt = virtual_rectified(calib)?;
    let (vl, vr) = render_stereo(world, &virt, params, pose, seq)?;
    let [(kl, rl), (kr, rr)] = cameras(calib);
    let mut left = GrayImage::filled(kl.width, kl.height, 0);
    let mut right = GrayImage::filled(kr.width, kr.height, 0);
    let views = [(&kl, &rl, &vl), (&kr, &rr, &vr)];
    // One item per output row of either image; the cores take them as they become free.
    let rows: Vec<(usize, usize, &mut [u8])> = left
        .as_mut_slice()
        .chunks_mut(kl.width.max(1) as usize)
        .enumerate()
        .map(|(y, row)| (0, y, row))
        .chain(
            right
                .as_mut_slice()
                .chunks_mut(kr.width.max(1) as usize)
                .enumerate()
                .map(|(y, row)| (1, y, row)),
        )
        .collect();
    par_each(
        rows,
        || (),
        |(), (i, y, out)| {
            if let Some(&(k, rot, src)) = views.get(i) {
                for (x, px) in out.iter_mut().enumerate() {
                    *px = virtual_xy(k, rot, x as f64, y as f64).map_or(0, |[xn, yn]| {
                        bilinear(
                            src,
                            virt.left.fx * xn + virt.left.cx,
                            virt.left.fy * yn + virt.left.cy,
                        )
                    });
                }
            }
        },
    );
    Ok((left, right))
}

/// The right camera's centre in the left camera frame: `-Rᵀ·T`.
fn right_centre(calib: &StereoCalibration) -> Vector3<f64> {
    (calib.right_from_left().inverse() * Point3::origin()).coords
}

/// Each real camera with the rotation taking its rays into its virtual camera's frame: the
/// identity for the left, `Rᵀ` for the right (its virtual camera has the left's orientation).
fn cameras(calib: &StereoCalibration) -> [(Intrinsics, Matrix3<f64>); 2] {
    let r = calib.right_from_left().rotation.to_rotation_matrix();
    [(calib.left, Matrix3::identity()), (calib.right, r.matrix().transpose())]
}

/// Every border pixel centre of camera `k`.
fn border(k: &Intrinsics) -> impl Iterator<Item = (f64, f64)> {
    let (w, h) = (k.width.saturating_sub(1), k.height.saturating_sub(1));
    let rows = (0..=w).flat_map(move |u| [(u, 0), (u, h)]);
    let cols = (0..=h).flat_map(move |v| [(0, v), (w, v)]);
    rows.chain(cols).map(|(u, v)| (f64::from(u), f64::from(v)))
}

/// Normalized virtual-camera coordinates of the ray through real pixel `(u, v)`; `None` where
/// the distortion model cannot be inverted or the ray points behind the virtual camera.
fn virtual_xy(k: &Intrinsics, rot: &Matrix3<f64>, u: f64, v: f64) -> Option<[f64; 2]> {
    let n = k.unproject(u, v)?;
    let d = rot * Vector3::new(n.x, n.y, 1.0);
    (d.z > 1e-9).then(|| [d.x / d.z, d.y / d.z])
}

/// `img` bilinearly interpolated at `(x, y)` (pixel centres at integers), black outside.
fn bilinear(img: &GrayImage, x: f64, y: f64) -> u8 {
    if !(x >= 0.0 && y >= 0.0) {
        return 0;
    }
    // Truncation is the floor for non-negative values; `as` saturates huge ones.
    let (x0, y0) = (x as u32, y as u32);
    let (fx, fy) = (x - f64::from(x0), y - f64::from(y0));
    let at = |dx: u32, dy: u32| {
        img.get(x0.saturating_add(dx), y0.saturating_add(dy)).map_or(0.0, f64::from)
    };
    let top = at(0, 0) + (at(1, 0) - at(0, 0)) * fx;
    let bottom = at(0, 1) + (at(1, 1) - at(0, 1)) * fx;
    (top + (bottom - top) * fy + 0.5).clamp(0.0, 255.0) as u8
}
