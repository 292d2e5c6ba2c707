//! One folder of a camera's images, as every calibration command reads them (two folders of
//! one directory are [`super::pairs`]). Every command's error wraps [`FolderError`], whose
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

/// The images of one folder, `(name, path, image)` in name order, all of one size; `layout`
/// says what was expected, for errors.
pub fn read_folder(
    dir: &Path,
    layout: &'static str,
) -> Result<Vec<(String, PathBuf, GrayImage)>, FolderError> {
    let mut out: Vec<(String, PathBuf, GrayImage)> = Vec::new();
    for item in load_images(dir, layout)? {
        let (name, path, image) = item?;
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

/// The images of one folder, `(name, path, image)` in name order, of any sizes; none when it
/// holds none. `layout` says what was expected, for errors.
pub fn read_images(
    dir: &Path,
    layout: &'static str,
) -> Result<Vec<(String, PathBuf, GrayImage)>, FolderError> {
    load_images(dir, layout)?.collect()
}

/// One image of a folder, `(name, path, image)`, or why it could not be read.
type Loaded = Result<(String, PathBuf, GrayImage), FolderError>;

/// The images of `dir` in name order, each loaded when it is taken.
fn load_images<'a>(
    dir: &'a Path,
    layout: &'static str,
) -> Result<impl Iterator<Item = Loaded> + 'a, FolderError> {
    let names = list_images(dir, layout)?;
    Ok(names.into_iter().map(move |name| {
        let path = dir.join(&name);
        let image = load(&path)?;
        Ok((name, path, image))
    }))
}

/// The first of `images`, or [`FolderError::NoImages`] for `dir` when there is none: a
/// calibration takes the image size from it.
pub(crate) fn first_image<'a, T>(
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
