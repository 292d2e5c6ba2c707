//! One localization pipeline (issue 18): outside the laser path, the vision path, the fusion
//! and `src/localize/`, no code calls the step functions (`laser_step`, `vision_step`,
//! `fuse`). The daemon, replay, the experiments and the tools drive
//! `dsloc::localize::Localizer`, so what is measured is what the robot runs. (`sim pairs` and
//! `scanmatch --pairs-out` call `trimmed_icp` itself: they export ICP pairs, not steps.)

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::repo;
use std::path::{Path, PathBuf};

/// The step functions only the pipeline composes.
const STEPS: [&str; 4] = ["laser_step", "laser_step_on_share", "vision_step", "fuse"];
/// Where they are defined, and the pipeline.
const OWNERS: [&str; 4] = ["src/laser", "src/vision", "src/fusion", "src/localize"];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The file's code before its test module, without comments.
fn non_test_code(text: &str) -> String {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    code.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// Whether `word` appears in `code` as a whole identifier.
fn names(code: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    code.match_indices(word).any(|(at, _)| {
        let before = code[..at].chars().next_back().is_none_or(|c| !ident(c));
        let after = code[at + word.len()..].chars().next().is_none_or(|c| !ident(c));
        before && after
    })
}

#[test]
fn only_the_localizer_composes_a_step() {
    let root = repo();
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    assert!(files.len() > 50, "found only {} files under src/", files.len());
    let mut offenders = Vec::new();
    for file in &files {
        let rel = file.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
        let is_test = rel.ends_with("/tests.rs") || rel.contains("/tests/");
        if OWNERS.iter().any(|o| rel.starts_with(o)) || is_test {
            continue;
        }
        let code = non_test_code(&std::fs::read_to_string(file).unwrap());
        for step in STEPS {
            if names(&code, step) {
                offenders.push(format!("{rel}: {step}"));
            }
        }
    }
    assert!(offenders.is_empty(), "steps composed outside src/localize/: {offenders:#?}");
}

#[test]
fn the_check_finds_a_step_where_there_is_one() {
    let code = non_test_code("use crate::laser::laser_step;\n// fuse( in a comment\nfn f() {}");
    assert!(names(&code, "laser_step") && !names(&code, "fuse"));
    assert!(!names("laser_step_on_share(x)", "laser_step"));
    assert!(names("let f = fuse(&e, k, p);", "fuse"));
    let tested = non_test_code("fn a() {}\n#[cfg(test)]\nmod tests { fn b() { fuse(); } }");
    assert!(!names(&tested, "fuse"));
}
