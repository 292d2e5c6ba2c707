//! The two-folder layout of the stereo pair (`DIR/left/`, `DIR/right/`) and the laser camera
//! (`DIR/off/`, `DIR/on/`): one view per file name in both folders, taken in name order (e.g.
//! `000.png`, `001.png`, ...).

use super::folder::{list_images, load, FolderError};
use dsloc_hal::GrayImage;
use std::path::{Path, PathBuf};

/// A directory's two folders of images of the same names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PairLayout {
    /// The folders, e.g. `["left", "right"]`.
    pub folders: [&'static str; 2],
    /// The layout, for messages, e.g. "left/ and right/ folders of PNG images".
    pub description: &'static str,
}

/// One name's two images, in the order of the layout's folders.
#[derive(Debug, Clone)]
pub struct ImagePair {
    /// The file name shared by both images (e.g. `003.png`).
    pub name: String,
    /// The images' paths.
    pub paths: [PathBuf; 2],
    /// The images.
    pub images: [GrayImage; 2],
}

impl PairLayout {
    /// Every name of the first folder of `dir` with its partner in the second, in name order: each
    /// image must have its partner, and all must share one size.
    pub fn read(&self, dir: &Path) -> Result<Vec<ImagePair>, FolderError> {
        let (folders, layout) = (self.folders, self.description);
        if !dir.is_dir() {
            return Err(FolderError::MissingDirectory { path: dir.to_path_buf(), layout });
        }
        let (a_dir, b_dir) = (dir.join(folders[0]), dir.join(folders[1]));
        let (a_names, b_names) = (list_images(&a_dir, layout)?, list_images(&b_dir, layout)?);
        for (names, own, other) in [(&a_names, &a_dir, &b_dir), (&b_names, &b_dir, &a_dir)] {
            if let Some(n) = names.iter().find(|n| !other.join(n).is_file()) {
                return Err(FolderError::Unpaired {
                    path: own.join(n),
                    missing: other.join(n),
                    layout,
                });
            }
        }
        if a_names.is_empty() {
            return Err(FolderError::NoImages { dir: dir.to_path_buf(), layout });
        }
        let mut pairs: Vec<ImagePair> = Vec::with_capacity(a_names.len());
        for name in a_names {
            let paths = [a_dir.join(&name), b_dir.join(&name)];
            let images = [load(&paths[0])?, load(&paths[1])?];
            let pair = ImagePair { name, paths, images };
            let first = pairs.first().unwrap_or(&pair);
            let first_size = (first.images[0].width(), first.images[0].height());
            for (img, path) in pair.images.iter().zip(&pair.paths) {
                let size = (img.width(), img.height());
                if size != first_size {
                    let first = first.paths[0].clone();
                    return Err(FolderError::MixedSizes {
                        path: path.clone(),
                        size,
                        first,
                        first_size,
                    });
                }
            }
            pairs.push(pair);
        }
        Ok(pairs)
    }

    /// Write image pairs as [`PairLayout::read`] reads them: `dir/FOLDER/NNN.png`.
    pub fn write(
        &self,
        dir: &Path,
        pairs: &[(GrayImage, GrayImage)],
    ) -> Result<Vec<PathBuf>, std::io::Error> {
        let folders = self.folders;
        let mut written = Vec::new();
        for side in folders {
            std::fs::create_dir_all(dir.join(side))?;
        }
        for (i, (a, b)) in pairs.iter().enumerate() {
            for (side, img) in folders.iter().zip([a, b]) {
                let path = dir.join(side).join(format!("{i:03}.png"));
                img.save_png(&path).map_err(std::io::Error::other)?;
                written.push(path);
            }
        }
        Ok(written)
    }
}
