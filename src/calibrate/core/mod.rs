//! What the calibration procedures share: the board and its detection (a chessboard or a
//! ChArUco board, [`target`], [`chessboard`], [`charuco`]), the image folders and the
//! two-folder layout ([`folder`], [`pairs`]), the OpenCV calls all of them make (`solve`),
//! the one outlier rule (`outliers`), the one configuration-fragment writer ([`fragment`]),
//! boards rendered by the simulator (`simulate`), and the one error of all of these,
//! [`DetectionError`], which each procedure's error wraps.

pub mod charuco;
pub mod chessboard;
pub mod error;
pub mod folder;
pub mod fragment;
pub(crate) mod outliers;
pub mod pairs;
pub(crate) mod simulate;
pub(crate) mod solve;
pub mod target;

pub use charuco::Dictionary;
pub use chessboard::find_corners;
pub use error::DetectionError;
pub use folder::{read_folder, read_images, FolderError};
pub use fragment::toml_fragment;
pub use outliers::RejectedView;
pub use pairs::{ImagePair, PairLayout};
pub use simulate::BoardPose;
pub use target::{detect, Detection, Pattern, Target};
