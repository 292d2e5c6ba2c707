//! The image folders the calibration commands share: two folders of one directory holding
//! images of the same names (`left/`, `right/` for the stereo pair; `off/`, `on/` for the laser
//! camera), or one folder of a camera. Every command's error wraps [`FolderError`], whose
//! messages say the layout the command expected.

use dsloc_hal::GrayImage;
use std::path::{Path, PathBuf};

/// Why a folder could not be read; `layout` is what the command expected, e.g. "left/ and
/// right/ folders of PNG images".
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The directory does not exist or is not a directory.
    #[error("{}: no such directory (expected {layout})", path.display())]
    MissingDirectory {
        /// The directory looked for.
        path: PathBuf,
        /// The layout expected.
        layout: &'static str,
    },
    /// A directory could not be listed.
    #[error("{}: cannot list: {source}", path.display())]
    List {
        /// The directory.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// An image could not be read or decoded.
    #[error("{}: unreadable image: {message}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// An image of one folder has no image of the same name in the other.
    #[error("{}: no matching image {} (expected {layout})", path.display(), missing.display())]
    Unpaired {
        /// The image without a partner.
        path: PathBuf,
        /// The partner looked for.
        missing: PathBuf,
        /// The layout expected.
        layout: &'static str,
    },
    /// The images do not all have one size.
    #[error(
        "{}: {}×{} pixels, but {} is {}×{}: all images must have one size",
        path.display(), size.0, size.1, first.display(), first_size.0, first_size.1
    )]
    MixedSizes {
        /// The image of another size.
        path: PathBuf,
        /// Its size, pixels.
        size: (u32, u32),
        /// The first image.
        first: PathBuf,
        /// The first image's size, pixels.
        first_size: (u32, u32),
    },
    /// The folder holds no images.
    #[error("{}: no images (expected {layout})", dir.display())]
    NoImages {
        /// The folder.
        dir: PathBuf,
        /// The layout expected.
        layout: &'static str,
    },
}

/// One name's two images, in the order of the folders given to [`read_pairs`].
pub(super) struct NamedPair {
    pub name: String,
    pub paths: [PathBuf; 2],
    pub images: [GrayImage; 2],
}

/// The images of one folder, `(name, path, image)` in name order, all of one size; `layout`
/// says what was expected, for errors.
pub fn read_folder(
    dir: &Path,
    layout: &'static str,
) -> Result<Vec<(String, PathBuf, GrayImage)>, FolderError> {
    let mut out: Vec<(String, PathBuf, GrayImage)> = Vec::new();
    for name in list_images(dir, layout)? {
        let path = dir.join(&name);
        let image = load(&path)?;
        if let Some((_, first, f)) = out.first() {
            let (size, first_size) = ((image.width(), image.height()), (f.width(), f.height()));
            if size != first_size {
                let first = first.clone();
                return Err(FolderError::MixedSizes { path, size, first, first_size });
            }
        }
        out.push((name, path, image));
    }
    if out.is_empty() {
        return Err(FolderError::NoImages { dir: dir.to_path_buf(), layout });
    }
    Ok(out)
}

/// The first of `images`, or [`FolderError::NoImages`] for `dir` when there is none: a
/// calibration takes the image size from it.
pub(super) fn first_image<'a, T>(
    images: &'a [T],
    dir: &Path,
    layout: &'static str,
) -> Result<&'a T, FolderError> {
    images.first().ok_or_else(|| FolderError::NoImages { dir: dir.to_path_buf(), layout })
}

/// The image files of `dir`, by name.
pub(super) fn list_images(dir: &Path, layout: &'static str) -> Result<Vec<String>, FolderError> {
    if !dir.is_dir() {
        return Err(FolderError::MissingDirectory { path: dir.to_path_buf(), layout });
    }
    let list = |source| FolderError::List { path: dir.to_path_buf(), source };
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(list)? {
        let name = entry.map_err(list)?.file_name().to_string_lossy().into_owned();
        let lower = name.to_ascii_lowercase();
        if [".png", ".jpg", ".jpeg", ".pgm", ".bmp"].iter().any(|e| lower.ends_with(e)) {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// One image, 8-bit gray.
pub(super) fn load(path: &Path) -> Result<GrayImage, FolderError> {
    GrayImage::load(path).map_err(|e| FolderError::Unreadable {
        path: path.to_path_buf(),
        message: e.source.to_string(),
    })
}

/// Every name of `dir/folders[0]` with its partner in `dir/folders[1]`, in name order: each
/// image must have its partner, and all must share one size.
pub(super) fn read_pairs(
    dir: &Path,
    folders: [&str; 2],
    layout: &'static str,
) -> Result<Vec<NamedPair>, FolderError> {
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
    let mut pairs: Vec<NamedPair> = Vec::with_capacity(a_names.len());
    for name in a_names {
        let paths = [a_dir.join(&name), b_dir.join(&name)];
        let images = [load(&paths[0])?, load(&paths[1])?];
        let pair = NamedPair { name, paths, images };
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

/// Write image pairs as [`read_pairs`] reads them: `dir/folders[k]/NNN.png`.
pub(super) fn write_pairs(
    dir: &Path,
    folders: [&str; 2],
    pairs: &[(GrayImage, GrayImage)],
) -> Result<Vec<PathBuf>, std::io::Error> {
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
