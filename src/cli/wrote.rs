//! What a command wrote, said once at its end, one line per file or folder:
//! `dsloc: wrote out/run.mcap (22 steps, 17.8 MB)`, `dsloc: wrote out/maps/ (4 files, 465.5 kB)`.

use crate::output::{human_size, total_size};
use std::path::{Path, PathBuf};

/// A file written; `what` (e.g. "22 steps") goes before its size, when not empty.
pub(super) fn file(path: &Path, what: &str) {
    line(&path.display().to_string(), what, total_size([path]));
}

/// Files written into the folder `dir`; `what` (e.g. "12 views, 24 images") goes before their
/// size. Only the files written count, not what else the folder holds.
pub(super) fn folder(dir: &Path, files: &[PathBuf], what: &str) {
    let name = dir.display().to_string();
    let name = if name.ends_with('/') { name } else { format!("{name}/") };
    line(&name, what, total_size(files.iter().map(PathBuf::as_path)));
}

fn line(name: &str, what: &str, bytes: u64) {
    let size = human_size(bytes);
    if what.is_empty() {
        println!("dsloc: wrote {name} ({size})");
    } else {
        println!("dsloc: wrote {name} ({what}, {size})");
    }
}

/// `n` and the noun, plural unless `n` is 1: "1 view", "24 images".
pub(super) fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("{n} {noun}")
    } else {
        format!("{n} {noun}s")
    }
}
