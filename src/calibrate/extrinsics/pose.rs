//! The geometry of `dsloc calibrate extrinsics`: the measured board pose, the board's pose in
//! the camera from its corners (PnP), and a camera-to-robot transform as a [`Mount`].

use super::ExtrinsicsError;
use crate::calibrate::core::solve::solve_pnp;
use crate::calibrate::core::{detect, BoardPose, DetectionError, Pattern, Target};
use dsloc_hal::{GrayImage, Intrinsics, Mount};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use opencv::core::{Point2f, Point3f, Vector};

/// `z,y,up,yaw,pitch,roll` (mm, degrees; the world format's board pose) as a [`BoardPose`].
pub fn parse_board_pose(text: &str) -> Result<BoardPose, ExtrinsicsError> {
    let bad = |reason: String| ExtrinsicsError::InvalidParams {
        key: format!("--board-pose {text}"),
        reason,
    };
    let values = text
        .split(',')
        .map(|v| v.trim().parse::<f64>().map_err(|_| bad(format!("{v:?} is not a number"))))
        .collect::<Result<Vec<f64>, _>>()?;
    let [z, y, up, yaw, pitch, roll] = values[..] else {
        return Err(bad(format!(
            "{} values, expected 6: z,y,up (mm) and yaw,pitch,roll (degrees)",
            values.len()
        )));
    };
    if let Some(v) = [z, y, up].into_iter().find(|v| !(v.is_finite() && v.abs() <= 1e7)) {
        return Err(bad(format!("position {v} mm must be finite, within 10 km")));
    }
    if let Some(v) = [yaw, pitch, roll].into_iter().find(|v| !(v.is_finite() && v.abs() <= 360.0)) {
        return Err(bad(format!("angle {v} must be within -360..=360 degrees")));
    }
    Ok(BoardPose { center_mm: [z, y, up], yaw_deg: yaw, pitch_deg: pitch, roll_deg: roll })
}

/// The board frame (origin at the centre of the inner-corner grid, as in the world format)
/// into the robot frame.
pub fn robot_from_board(pose: &BoardPose) -> Isometry3<f64> {
    let mount = Mount {
        position_mm: pose.center_mm,
        yaw_deg: pose.yaw_deg,
        pitch_deg: pose.pitch_deg,
        roll_deg: pose.roll_deg,
    };
    mount.robot_from_camera()
}

/// The camera's axes with all mount angles zero, in robot axes (columns x, y, z).
fn base() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0)
}

/// The [`Mount`] whose `robot_from_camera` is `iso`. `Mount::rotation` is
/// yaw·pitch·base·roll = Rz(yaw)·Ry(pitch)·Rx(roll)·base, so R·baseᵀ has ZYX Euler angles
/// (yaw, pitch, roll).
pub fn mount_from_isometry(iso: &Isometry3<f64>) -> Mount {
    let r = iso.rotation.to_rotation_matrix().into_inner() * base().transpose();
    let (roll, pitch, yaw) = Rotation3::from_matrix(&r).euler_angles();
    let t = iso.translation.vector;
    Mount {
        position_mm: [t.x, t.y, t.z],
        yaw_deg: yaw.to_degrees(),
        pitch_deg: pitch.to_degrees(),
        roll_deg: roll.to_degrees(),
    }
}

/// The mean gray level of the 3×3 pixels around `(u, v)`; `None` outside the image.
fn sample(image: &GrayImage, u: f64, v: f64) -> Option<f64> {
    let (w, h) = (i64::from(image.width()), i64::from(image.height()));
    let (cu, cv) = (u.round() as i64, v.round() as i64);
    if cu < 1 || cv < 1 || cu + 1 >= w || cv + 1 >= h {
        return None;
    }
    let data = image.as_slice();
    let sum: u32 = (-1..=1)
        .flat_map(|dv| (-1..=1).map(move |du| ((cv + dv) * w + cu + du) as usize))
        .filter_map(|i| data.get(i).map(|&p| u32::from(p)))
        .sum();
    Some(f64::from(sum) / 9.0)
}

/// The corners in the board frame's order: corner `(i, j)` at index `j·cols + i`, `i` along
/// the board's x axis from its black top-left square. OpenCV may start the grid at any
/// corner: a mirrored grid (seen from behind) has its rows reversed, and a grid turned by a
/// half turn (found from the colour of the square beyond corner 0, black in the board frame)
/// is reversed. Needs `cols + rows` odd, so that a half turn changes that colour.
pub(crate) fn orient_corners(
    corners: &[[f64; 2]],
    image: &GrayImage,
    cols: usize,
    rows: usize,
) -> Vec<[f64; 2]> {
    let at = |c: &[[f64; 2]], i: usize, j: usize| c[j * cols + i];
    let mut c = corners.to_vec();
    let (o, x, y) = (at(&c, 0, 0), at(&c, 1, 0), at(&c, 0, 1));
    let cross = (x[0] - o[0]) * (y[1] - o[1]) - (x[1] - o[1]) * (y[0] - o[0]);
    if cross < 0.0 {
        c = (0..rows)
            .flat_map(|j| (0..cols).map(move |i| (i, rows - 1 - j)))
            .map(|(i, j)| at(corners, i, j))
            .collect();
    }
    let (o, x, y) = (at(&c, 0, 0), at(&c, 1, 0), at(&c, 0, 1));
    let point = |a: f64, b: f64| {
        [o[0] + a * (x[0] - o[0]) + b * (y[0] - o[0]), o[1] + a * (x[1] - o[1]) + b * (y[1] - o[1])]
    };
    let (beyond, beside) = (point(-0.5, -0.5), point(0.5, -0.5));
    let dark = sample(image, beyond[0], beyond[1]);
    let light = sample(image, beside[0], beside[1]);
    if let (Some(d), Some(l)) = (dark, light) {
        if d > l {
            c.reverse();
        }
    }
    c
}

/// The board's inner corners in the board frame (origin at the grid centre), in the corner
/// order of [`orient_corners`]: the board points of both mount calibrations.
pub(crate) fn board_points_centred(cols: u32, rows: u32, square_mm: f64) -> Vec<Vector3<f64>> {
    let (ci, cj) = (f64::from(cols - 1) / 2.0, f64::from(rows - 1) / 2.0);
    (0..rows)
        .flat_map(|j| {
            (0..cols).map(move |i| {
                Vector3::new((f64::from(i) - ci) * square_mm, (f64::from(j) - cj) * square_mm, 0.0)
            })
        })
        .collect()
}

/// The board's pose in the camera (`X_cam = T · X_board`) from its oriented corners, and the
/// RMS reprojection error of the corners, px.
pub(crate) fn camera_from_board(
    corners: &[[f64; 2]],
    k: &Intrinsics,
    (cols, rows, square_mm): (u32, u32, f64),
) -> Result<(Isometry3<f64>, f64), DetectionError> {
    camera_from_points(&board_points_centred(cols, rows, square_mm), corners, k)
}

/// Board points (board frame) and where they are in the image, px, in step.
pub(crate) type BoardInImage = (Vec<Vector3<f64>>, Vec<[f64; 2]>);

/// The board's points (board frame, origin at the grid centre) and where they are in `image`:
/// a chessboard's corners put in the board frame's order by [`orient_corners`], a ChArUco
/// board's by their ids; `None` when the board is not found.
pub(crate) fn board_in_image(
    image: &GrayImage,
    target: &Target,
) -> Result<Option<BoardInImage>, DetectionError> {
    let found = detect(image, target)?;
    let Some(found) = found else { return Ok(None) };
    let raw: Vec<[f64; 2]> =
        found.points.iter().map(|c| [f64::from(c.x), f64::from(c.y)]).collect();
    let (cols, rows, s) = (target.cols, target.rows, target.square_mm);
    Ok(Some(match target.pattern {
        Pattern::Chessboard => (
            board_points_centred(cols, rows, s),
            orient_corners(&raw, image, cols as usize, rows as usize),
        ),
        Pattern::Charuco { .. } => {
            let (ci, cj) = (f64::from(cols - 1) / 2.0, f64::from(rows - 1) / 2.0);
            let at = |id: u32| {
                let (i, j) = (f64::from(id % cols), f64::from(id / cols));
                Vector3::new((i - ci) * s, (j - cj) * s, 0.0)
            };
            (found.ids.iter().map(|&id| at(id)).collect(), raw)
        }
    }))
}

/// The board's pose in the camera from its points `board` (board frame) seen at `corners`,
/// and their RMS reprojection error, px.
pub(crate) fn camera_from_points(
    board: &[Vector3<f64>],
    corners: &[[f64; 2]],
    k: &Intrinsics,
) -> Result<(Isometry3<f64>, f64), DetectionError> {
    let object: Vector<Point3f> =
        board.iter().map(|p| Point3f::new(p.x as f32, p.y as f32, 0.0)).collect();
    let image: Vector<Point2f> =
        corners.iter().map(|c| Point2f::new(c[0] as f32, c[1] as f32)).collect();
    let (r, t) = solve_pnp(&object, &image, k)?;
    let iso = Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(r));
    let mut sum = 0.0;
    for (p, c) in board.iter().zip(corners) {
        let q = k.project(&(iso * nalgebra::Point3::from(*p)).coords);
        sum += q.map_or(f64::INFINITY, |q| (q.x - c[0]).powi(2) + (q.y - c[1]).powi(2));
    }
    Ok((iso, (sum / board.len().max(1) as f64).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mount_survives_the_round_trip_through_its_isometry() {
        let m = Mount {
            position_mm: [50.0, 60.0, 600.0],
            yaw_deg: 12.0,
            pitch_deg: 15.0,
            roll_deg: -3.0,
        };
        let back = mount_from_isometry(&m.robot_from_camera());
        for (a, b) in
            [(m.yaw_deg, back.yaw_deg), (m.pitch_deg, back.pitch_deg), (m.roll_deg, back.roll_deg)]
        {
            assert!((a - b).abs() < 1e-9, "{m:?} {back:?}");
        }
        assert!((Vector3::from(m.position_mm) - Vector3::from(back.position_mm)).norm() < 1e-9);
    }

    #[test]
    fn the_board_points_are_centred() {
        let p = board_points_centred(9, 6, 50.0);
        assert_eq!(p.len(), 54);
        assert!(p.iter().map(|v| v.x + v.y).sum::<f64>().abs() < 1e-9);
        assert_eq!(p[1].x - p[0].x, 50.0);
    }

    #[test]
    fn board_poses_need_six_finite_values() {
        let p = parse_board_pose("1000, 0, 600, 5, -10, 2").unwrap();
        assert_eq!(p.center_mm, [1000.0, 0.0, 600.0]);
        assert_eq!((p.yaw_deg, p.pitch_deg, p.roll_deg), (5.0, -10.0, 2.0));
        for bad in ["1000,0,600", "1000,0,600,0,0,x", "1e9,0,0,0,0,0", "0,0,0,0,400,0"] {
            let e = parse_board_pose(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("--board-pose {bad}")), "{e}");
        }
    }
}
