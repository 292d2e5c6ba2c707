//! The stereo cameras of a EuRoC MAV / ASL dataset folder:
//!
//! ```text
//! mav0/cam0/sensor.yaml      left camera: intrinsics and T_BS (body from sensor, metres)
//! mav0/cam0/data.csv         "#timestamp [ns],filename", then "<ns>,<file>" per frame
//! mav0/cam0/data/<file>      8-bit gray PNG
//! mav0/cam1/...              right camera, the same
//! ```
//!
//! Only `camera_model: pinhole` with `distortion_model: radial-tangential` is supported. The
//! EuRoC body frame (the IMU's) is used only to relate the two cameras: the robot frame is
//! taken to be the left camera's, so the calibration's `left_mount` is at the origin with all
//! angles zero (forward = the left optical axis).

mod error;
#[cfg(test)]
mod tests;
mod write;
mod yaml;

pub use error::EurocError;
pub use write::{write_folder, write_sensor_yaml};

use dsloc_hal::{FrameMeta, GrayImage, Intrinsics, Mount, Stamp, StereoCalibration, StereoFrame};
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use yaml::Document;

/// How far `RᵀR` of `T_BS`'s rotation part may be from the identity (the files carry about
/// 12 digits, but hand-edited ones fewer); the rotation is re-orthonormalized.
const ORTHONORMAL_TOLERANCE: f64 = 1e-3;

/// A EuRoC stereo sequence: the calibration and the frame pairs, read when opened; the images
/// are read pair by pair with [`EurocStereo::load_pair`].
#[derive(Debug, Clone)]
pub struct EurocStereo {
    /// The `mav0` folder.
    pub root: PathBuf,
    /// From `cam0/sensor.yaml` (left) and `cam1/sensor.yaml` (right); `left_mount` is the
    /// robot origin (see the [module docs](self)) and `rectified` is false.
    pub calibration: StereoCalibration,
    /// The frames both cameras have, by timestamp.
    pub pairs: Vec<EurocPair>,
    /// How many frames only one of the cameras has (they are left out of `pairs`).
    pub unpaired: usize,
}

/// One stereo pair: the timestamp both cameras list, and the two image files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EurocPair {
    /// The capture time in nanoseconds, from `data.csv`.
    pub stamp_ns: u64,
    /// The left (`cam0`) image.
    pub left: PathBuf,
    /// The right (`cam1`) image.
    pub right: PathBuf,
}

impl EurocStereo {
    /// Read the calibration and the frame lists of both cameras.
    ///
    /// `dir` is the folder holding `mav0/`, or `mav0/` itself.
    pub fn open(dir: &Path) -> Result<EurocStereo, EurocError> {
        let root = find_root(dir)?;
        let (left, body_from_left) = read_camera(&root.join("cam0"))?;
        let (right, body_from_right) = read_camera(&root.join("cam1"))?;
        let calibration = stereo_calibration(left, right, &body_from_left, &body_from_right);
        let left_frames = read_data_csv(&root.join("cam0"))?;
        let right_frames = read_data_csv(&root.join("cam1"))?;
        let (pairs, unpaired) = pair_frames(left_frames, right_frames);
        Ok(EurocStereo { root, calibration, pairs, unpaired })
    }

    /// Load pair `index` as the stereo camera would deliver it: `meta.seq = index`, both
    /// stamps the pair's timestamp. Each image must have its camera's calibrated size.
    pub fn load_pair(&self, index: usize) -> Result<StereoFrame, EurocError> {
        let count = self.pairs.len();
        let pair = self.pairs.get(index).ok_or(EurocError::NoSuchPair { index, count })?;
        let left = load_image(&pair.left, "cam0", &self.calibration.left)?;
        let right = load_image(&pair.right, "cam1", &self.calibration.right)?;
        let stamp = Stamp(pair.stamp_ns);
        Ok(StereoFrame {
            meta: FrameMeta { seq: index as u64, stamp },
            right_stamp: stamp,
            left,
            right,
        })
    }
}

/// The `mav0` folder: `dir/mav0`, or `dir` itself when it holds `cam0/`.
fn find_root(dir: &Path) -> Result<PathBuf, EurocError> {
    std::fs::metadata(dir).map_err(|source| EurocError::Io { path: dir.into(), source })?;
    let mav0 = dir.join("mav0");
    if mav0.join("cam0").is_dir() {
        Ok(mav0)
    } else if dir.join("cam0").is_dir() {
        Ok(dir.to_path_buf())
    } else {
        Err(EurocError::NotEuroc { path: dir.into() })
    }
}

/// The intrinsics and `body_from_camera` (metres) from `<camera_dir>/sensor.yaml`.
fn read_camera(camera_dir: &Path) -> Result<(Intrinsics, Isometry3<f64>), EurocError> {
    let path = camera_dir.join("sensor.yaml");
    let text = read_text(&path, |path, line, message| EurocError::Syntax { path, line, message })?;
    parse_camera(&text, &path)
}

/// [`read_camera`] on the text of a `sensor.yaml`; `path` is for the errors.
pub(crate) fn parse_camera(
    text: &str,
    path: &Path,
) -> Result<(Intrinsics, Isometry3<f64>), EurocError> {
    let doc = Document::parse(text, path)?;
    if doc.entry("sensor_type").is_ok() {
        expect_value(&doc, "sensor_type", "camera")?;
    }
    expect_value(&doc, "camera_model", "pinhole")?;
    expect_value(&doc, "distortion_model", "radial-tangential")?;
    let ([w, h], line) = doc.numbers::<2>("resolution")?;
    let (width, height) = (doc.whole("resolution", w, line)?, doc.whole("resolution", h, line)?);
    let ([fx, fy, cx, cy], _) = doc.numbers::<4>("intrinsics")?;
    let ([k1, k2, p1, p2], _) = doc.numbers::<4>("distortion_coefficients")?;
    let distortion = [k1, k2, p1, p2, 0.0];
    let intrinsics = Intrinsics { width, height, fx, fy, cx, cy, distortion };
    let problems: Vec<(String, String)> =
        intrinsics.problems("").into_iter().map(|(key, reason)| (yaml_key(&key), reason)).collect();
    if !problems.is_empty() {
        return Err(EurocError::InvalidIntrinsics { path: path.into(), problems });
    }
    Ok((intrinsics, body_from_sensor(&doc)?))
}

/// The `sensor.yaml` spelling of an [`Intrinsics`] field.
fn yaml_key(field: &str) -> String {
    let key = match field {
        "width" => "resolution[0] (width)",
        "height" => "resolution[1] (height)",
        "fx" => "intrinsics[0] (fu)",
        "fy" => "intrinsics[1] (fv)",
        "cx" => "intrinsics[2] (cu)",
        "cy" => "intrinsics[3] (cv)",
        "distortion" => "distortion_coefficients",
        other => other,
    };
    key.to_string()
}

/// `key` must be the scalar `supported`.
fn expect_value(doc: &Document, key: &str, supported: &'static str) -> Result<(), EurocError> {
    let (found, line) = doc.scalar(key)?;
    if found == supported {
        return Ok(());
    }
    let (path, key, found) = (doc.path().into(), key.into(), found.into());
    Err(EurocError::Unsupported { path, line, key, found, supported })
}

/// `T_BS`: a 4×4 row-major rigid transform, body from sensor, metres.
fn body_from_sensor(doc: &Document) -> Result<Isometry3<f64>, EurocError> {
    for key in ["T_BS.rows", "T_BS.cols"] {
        let (text, line) = doc.scalar(key)?;
        if text != "4" {
            return Err(doc.value_error(key, line, format!("expected 4, found `{text}`")));
        }
    }
    let (data, line) = doc.numbers::<16>("T_BS.data")?;
    rigid(&Matrix4::from_row_slice(&data)).map_err(|message| EurocError::NotRigid {
        path: doc.path().into(),
        line,
        message,
    })
}

/// The isometry of a homogeneous matrix whose rotation part is orthonormal to within
/// [`ORTHONORMAL_TOLERANCE`]; the rotation is replaced by the nearest true rotation.
pub(crate) fn rigid(m: &Matrix4<f64>) -> Result<Isometry3<f64>, String> {
    let last = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
    if last.iter().zip([0.0, 0.0, 0.0, 1.0]).any(|(a, b)| (a - b).abs() > 1e-9) {
        let [a, b, c, d] = last;
        return Err(format!("last row is [{a}, {b}, {c}, {d}], not [0, 0, 0, 1]"));
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let off = (r.transpose() * r - Matrix3::identity()).amax();
    if off > ORTHONORMAL_TOLERANCE {
        return Err(format!(
            "rotation part is not orthonormal (RᵀR is {off:.1e} from the identity, more than \
             {ORTHONORMAL_TOLERANCE:.0e})"
        ));
    }
    if r.determinant() < 0.0 {
        return Err("rotation part is a reflection (determinant < 0)".into());
    }
    let svd = r.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err("rotation part cannot be orthonormalized".into());
    };
    let rotation = Rotation3::from_matrix_unchecked(u * v_t);
    let translation = Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Ok(Isometry3::from_parts(translation, UnitQuaternion::from_rotation_matrix(&rotation)))
}

/// The stereo calibration of two cameras given their poses in a common frame (metres):
/// `right_from_left = body_from_right⁻¹ · body_from_left`, the robot frame the left camera's.
pub(crate) fn stereo_calibration(
    left: Intrinsics,
    right: Intrinsics,
    body_from_left: &Isometry3<f64>,
    body_from_right: &Isometry3<f64>,
) -> StereoCalibration {
    let right_from_left = body_from_right.inverse() * body_from_left;
    StereoCalibration {
        left,
        right,
        rotation_right_from_left: right_from_left.rotation.scaled_axis().into(),
        translation_right_from_left_mm: (right_from_left.translation.vector * 1000.0).into(),
        left_mount: Mount { position_mm: [0.0; 3], yaw_deg: 0.0, pitch_deg: 0.0, roll_deg: 0.0 },
        rectified: false,
    }
}

/// The frames of `<camera_dir>/data.csv`: timestamp → (image path, line).
fn read_data_csv(camera_dir: &Path) -> Result<BTreeMap<u64, (PathBuf, usize)>, EurocError> {
    let path = camera_dir.join("data.csv");
    let text = read_text(&path, |path, line, message| EurocError::Csv { path, line, message })?;
    let mut frames = BTreeMap::new();
    for (number, raw) in text.lines().enumerate() {
        let line = number + 1;
        let content = raw.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let error = |message: String| EurocError::Csv { path: path.clone(), line, message };
        let fields: Vec<&str> = content.split(',').map(str::trim).collect();
        let [stamp, file] = fields[..] else {
            return Err(error(format!("expected `timestamp,filename`, found `{content}`")));
        };
        if file.is_empty() {
            return Err(error("the file name is empty".into()));
        }
        let stamp: u64 = stamp
            .parse()
            .map_err(|_| error(format!("`{stamp}` is not a timestamp in nanoseconds")))?;
        let image = camera_dir.join("data").join(file);
        if let Some((_, first)) = frames.insert(stamp, (image, line)) {
            return Err(error(format!("timestamp {stamp} is listed twice (also on line {first})")));
        }
    }
    Ok(frames)
}

/// The text of `path`; a file that is not UTF-8 is refused at its line, by `not_text`.
fn read_text(
    path: &Path,
    not_text: fn(PathBuf, usize, String) -> EurocError,
) -> Result<String, EurocError> {
    use dsloc_hal::text::{read_utf8, TextError};
    read_utf8(path).map_err(|e| match e {
        TextError::Io(source) => EurocError::Io { path: path.into(), source },
        TextError::NotUtf8 { line, .. } => not_text(path.into(), line, e.to_string()),
    })
}

/// The timestamps both cameras have, sorted, and how many frames only one has.
fn pair_frames(
    left: BTreeMap<u64, (PathBuf, usize)>,
    mut right: BTreeMap<u64, (PathBuf, usize)>,
) -> (Vec<EurocPair>, usize) {
    let total = left.len() + right.len();
    let pairs: Vec<EurocPair> = left
        .into_iter()
        .filter_map(|(stamp_ns, (left, _))| {
            right.remove(&stamp_ns).map(|(right, _)| EurocPair { stamp_ns, left, right })
        })
        .collect();
    let unpaired = total - 2 * pairs.len();
    (pairs, unpaired)
}

/// Read one image and check its size against its camera's calibration.
fn load_image(path: &Path, camera: &'static str, k: &Intrinsics) -> Result<GrayImage, EurocError> {
    let image =
        GrayImage::load(path).map_err(|source| EurocError::Image { path: path.into(), source })?;
    let (expected, found) = ([k.width, k.height], [image.width(), image.height()]);
    if expected != found {
        return Err(EurocError::ImageSize { path: path.into(), camera, expected, found });
    }
    Ok(image)
}
