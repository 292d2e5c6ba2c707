//! An 8-bit gray image, the one image type the cameras deliver.

use std::path::Path;

/// Row-major 8-bit gray pixels.
#[derive(Clone, PartialEq, Eq)]
pub struct GrayImage {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl std::fmt::Debug for GrayImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GrayImage({}x{})", self.width, self.height)
    }
}

/// The buffer does not hold width × height pixels.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("image buffer of {len} bytes does not hold {width}x{height} pixels")]
pub struct SizeMismatch {
    pub width: u32,
    pub height: u32,
    pub len: usize,
}

/// Writing or reading a PNG failed.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct PngError {
    pub path: String,
    #[source]
    pub source: ::image::ImageError,
}

impl GrayImage {
    /// An image of `width` × `height` pixels, all `value`.
    pub fn filled(width: u32, height: u32, value: u8) -> Self {
        GrayImage { width, height, data: vec![value; width as usize * height as usize] }
    }

    /// Wrap a row-major buffer.
    pub fn from_vec(width: u32, height: u32, data: Vec<u8>) -> Result<Self, SizeMismatch> {
        if data.len() != width as usize * height as usize {
            return Err(SizeMismatch { width, height, len: data.len() });
        }
        Ok(GrayImage { width, height, data })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// All pixels, row-major.
    pub fn as_slice(&self) -> &[u8] {
        &self.data
    }

    pub fn as_mut_slice(&mut self) -> &mut [u8] {
        &mut self.data
    }

    pub fn into_vec(self) -> Vec<u8> {
        self.data
    }

    /// One row of pixels; `None` past the last row.
    pub fn row(&self, y: u32) -> Option<&[u8]> {
        if y >= self.height {
            return None;
        }
        let w = self.width as usize;
        let start = y as usize * w;
        self.data.get(start..start + w)
    }

    /// The pixel at column `x`, row `y`; `None` outside the image.
    pub fn get(&self, x: u32, y: u32) -> Option<u8> {
        if x >= self.width || y >= self.height {
            return None;
        }
        self.data.get(y as usize * self.width as usize + x as usize).copied()
    }

    /// Write as an 8-bit gray PNG.
    pub fn save_png(&self, path: &Path) -> Result<(), PngError> {
        ::image::save_buffer(
            path,
            &self.data,
            self.width,
            self.height,
            ::image::ExtendedColorType::L8,
        )
        .map_err(|source| PngError { path: path.display().to_string(), source })
    }

    /// Read a PNG (or any format the `image` crate reads) and convert it to gray.
    pub fn load(path: &Path) -> Result<Self, PngError> {
        let img = ::image::open(path)
            .map_err(|source| PngError { path: path.display().to_string(), source })?
            .into_luma8();
        let (width, height) = img.dimensions();
        Ok(GrayImage { width, height, data: img.into_raw() })
    }
}
