//! The files and folders a command writes, made ready before it does any work: a missing
//! folder is created, and a folder that cannot be created or written into is an error naming
//! it, so that a bad output path fails at once rather than after the devices are open or the
//! trials have run.

use std::fs::OpenOptions;
use std::path::{Path, PathBuf};

/// An output path that cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A folder of the path exists as a file, so the folder cannot be made.
    #[error("{}: cannot create the folder: {} is a file", folder.display(), file.display())]
    FileInTheWay {
        /// The folder asked for.
        folder: PathBuf,
        /// The file standing where a folder must be (the folder itself or one of its parents).
        file: PathBuf,
    },
    /// The folder could not be created (permissions, a read-only file system, ...).
    #[error("{}: cannot create the folder: {source}", folder.display())]
    CreateFolder {
        folder: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// The folder exists, but no file can be created in it.
    #[error("{}: cannot write into the folder: {source}", folder.display())]
    FolderNotWritable {
        folder: PathBuf,
        /// What the file system said when a file was created there.
        #[source]
        source: std::io::Error,
    },
    /// A file to write is an existing folder.
    #[error("{}: is a folder; give a file name", path.display())]
    IsAFolder {
        /// The path given for the file.
        path: PathBuf,
    },
    /// A file to write exists and cannot be opened for writing.
    #[error("{}: cannot write the file: {source}", path.display())]
    FileNotWritable {
        path: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
}

/// Make `dir` ready to write files into: created with its parents when missing, and checked to
/// take a new file.
pub fn prepare_folder(dir: &Path) -> Result<(), OutputError> {
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    if let Err(source) = std::fs::create_dir_all(dir) {
        // ENOTDIR or EEXIST name no path: say which file is in the way.
        let blocker = dir.ancestors().find(|a| a.exists() && !a.is_dir());
        return Err(match blocker {
            Some(file) => {
                OutputError::FileInTheWay { folder: dir.to_path_buf(), file: file.to_path_buf() }
            }
            None => OutputError::CreateFolder { folder: dir.to_path_buf(), source },
        });
    }
    check_writable(dir)
}

/// Make the folder of the file `path` ready ([`prepare_folder`]) and check that `path` itself
/// can be written: not a folder, and opened for writing when it exists (left as it is).
pub fn prepare_file(path: &Path) -> Result<(), OutputError> {
    prepare_folder(path.parent().unwrap_or(Path::new("")))?;
    if path.is_dir() {
        return Err(OutputError::IsAFolder { path: path.to_path_buf() });
    }
    if path.exists() {
        OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|source| OutputError::FileNotWritable { path: path.to_path_buf(), source })?;
    }
    Ok(())
}

/// [`prepare_file`] on each path given.
pub fn prepare_files<'a>(paths: impl IntoIterator<Item = &'a Path>) -> Result<(), OutputError> {
    paths.into_iter().try_for_each(prepare_file)
}

/// Whether a file can be created in `dir`, by creating one and removing it: the permission bits
/// alone miss read-only mounts, ACLs and root.
fn check_writable(dir: &Path) -> Result<(), OutputError> {
    let probe = dir.join(format!(".dsloc-write-check-{}", std::process::id()));
    OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .map_err(|source| OutputError::FolderNotWritable { folder: dir.to_path_buf(), source })?;
    if let Err(e) = std::fs::remove_file(&probe) {
        tracing::warn!("{}: cannot remove the write check: {e}", probe.display());
    }
    Ok(())
}

/// The size of the files `paths`, summed (a path that is gone counts 0).
pub fn total_size<'a>(paths: impl IntoIterator<Item = &'a Path>) -> u64 {
    paths.into_iter().filter_map(|p| std::fs::metadata(p).ok()).map(|m| m.len()).sum()
}

/// A size for people: `512 B`, `41.3 kB`, `3.4 MB`, `1.2 GB` (powers of 1000).
pub fn human_size(bytes: u64) -> String {
    let b = bytes as f64;
    match bytes {
        0..1_000 => format!("{bytes} B"),
        1_000..1_000_000 => format!("{:.1} kB", b / 1e3),
        1_000_000..1_000_000_000 => format!("{:.1} MB", b / 1e6),
        _ => format!("{:.1} GB", b / 1e9),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn a_missing_folder_is_created_with_its_parents() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("a/b/c");
        prepare_folder(&dir).unwrap();
        assert!(dir.is_dir());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "the write check is removed");
        let file = tmp.path().join("x/y/run.mcap");
        prepare_file(&file).unwrap();
        assert!(file.parent().unwrap().is_dir());
        assert!(!file.exists(), "the file itself is left to its writer");
    }

    #[test]
    fn a_file_in_the_way_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("out");
        std::fs::write(&file, "").unwrap();
        let e = prepare_folder(&file.join("maps/deep")).unwrap_err();
        assert!(matches!(&e, OutputError::FileInTheWay { file: f, .. } if f == &file), "{e:?}");
        let text = e.to_string();
        assert!(text.contains("out/maps/deep: cannot create the folder:"), "{text}");
        assert!(text.ends_with(&format!("{} is a file", file.display())), "{text}");
        // The folder itself a file.
        let e = prepare_folder(&file).unwrap_err();
        assert!(matches!(e, OutputError::FileInTheWay { .. }), "{e:?}");
        let e = prepare_file(&file.join("run.mcap")).unwrap_err();
        assert!(matches!(e, OutputError::FileInTheWay { .. }), "{e:?}");
    }

    #[test]
    fn a_file_output_that_is_a_folder_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let e = prepare_file(tmp.path()).unwrap_err();
        assert!(matches!(e, OutputError::IsAFolder { .. }), "{e:?}");
        let existing = tmp.path().join("old.toml");
        std::fs::write(&existing, "kept").unwrap();
        prepare_file(&existing).unwrap();
        assert_eq!(std::fs::read_to_string(&existing).unwrap(), "kept");
    }

    #[test]
    fn a_folder_that_takes_no_file_is_refused() {
        // /proc/self is a folder that refuses new files, even to root (the tests run as root
        // in CI, where permission bits would not stop them).
        let e = prepare_folder(Path::new("/proc/self")).unwrap_err();
        assert!(matches!(e, OutputError::FolderNotWritable { .. }), "{e:?}");
        assert!(e.to_string().starts_with("/proc/self: cannot write into the folder: "), "{e}");
    }

    #[test]
    fn sizes_read_as_people_write_them() {
        assert_eq!(human_size(0), "0 B");
        assert_eq!(human_size(999), "999 B");
        assert_eq!(human_size(41_300), "41.3 kB");
        assert_eq!(human_size(3_400_000), "3.4 MB");
        assert_eq!(human_size(1_200_000_000), "1.2 GB");
    }
}
