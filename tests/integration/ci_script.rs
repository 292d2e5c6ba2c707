//! `.ci/run` runs what the README tells a new user to run: `make lint`, `make test`, then
//! `make run`, and fails when the main job fails, writes nothing, or colours a pipe. Run here
//! with a stand-in `make` first on PATH that logs its targets and plays each outcome.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::repo;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A copy of `.ci/run` in a tree of its own, with a stand-in `make` that logs its target to
/// `make.log` and, for `run`, does what `run_body` says (shell).
fn ci_tree(run_body: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let ci = dir.path().join(".ci");
    std::fs::create_dir(&ci).unwrap();
    let script = repo().join(".ci/run");
    std::fs::copy(&script, ci.join("run")).unwrap();
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let make = format!(
        "#!/usr/bin/env bash\necho \"$1\" >> \"$CI_TREE/make.log\"\n\
         if [ \"$1\" = run ]; then\n{run_body}\nfi\n"
    );
    std::fs::write(bin.join("make"), make).unwrap();
    set_executable(&bin.join("make"));
    dir
}

fn set_executable(p: &Path) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755)).unwrap();
}

fn run_ci(tree: &Path) -> (Output, Vec<String>) {
    let path: PathBuf = tree.join("bin");
    let out = Command::new("bash")
        .arg(tree.join(".ci/run"))
        .env("PATH", format!("{}:{}", path.display(), std::env::var("PATH").unwrap()))
        .env("CI_TREE", tree)
        .output()
        .unwrap();
    let log = std::fs::read_to_string(tree.join("make.log")).unwrap_or_default();
    (out, log.lines().map(str::to_string).collect())
}

const WRITES_OUTPUTS: &str = "mkdir -p out/maps; echo rec > out/run.mcap; echo png > \
                              out/maps/map.png; echo 'step 0: localized'";

#[test]
fn ci_runs_lint_test_then_the_main_job() {
    let tree = ci_tree(WRITES_OUTPUTS);
    let (out, targets) = run_ci(tree.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(targets, ["lint", "test", "run"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("step 0: localized"));
}

#[test]
fn ci_fails_when_the_main_job_fails() {
    // `dsloc replay` exits non-zero when a pose differs; make passes that on.
    let tree = ci_tree(&format!("{WRITES_OUTPUTS}; echo 'step 3: DIFFERS' >&2; exit 2"));
    let (out, targets) = run_ci(tree.path());
    assert!(!out.status.success());
    assert_eq!(targets, ["lint", "test", "run"]);
}

#[test]
fn ci_fails_when_the_main_job_writes_no_map() {
    let tree = ci_tree("mkdir -p out; echo rec > out/run.mcap");
    let (out, _) = run_ci(tree.path());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("out/maps/map.png"));
}

#[test]
fn ci_fails_when_the_main_job_colours_a_pipe() {
    let tree = ci_tree(&format!("{WRITES_OUTPUTS}; printf '\\033[32m INFO\\033[0m\\n' >&2"));
    let (out, _) = run_ci(tree.path());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("escape bytes"));
}

#[test]
fn ci_stops_at_a_failing_test_run() {
    let tree = ci_tree(WRITES_OUTPUTS);
    let make = tree.path().join("bin/make");
    let body = std::fs::read_to_string(&make).unwrap();
    std::fs::write(
        &make,
        body.replace("if [ \"$1\" = run ]", "[ \"$1\" = test ] && exit 1\nif [ \"$1\" = run ]"),
    )
    .unwrap();
    let (out, targets) = run_ci(tree.path());
    assert!(!out.status.success());
    assert_eq!(targets, ["lint", "test"]);
}

/// The Makefile's main job ends with the replay that checks the poses bit for bit.
#[test]
fn make_run_replays_its_recording() {
    let makefile = std::fs::read_to_string(repo().join("Makefile")).unwrap();
    let run = makefile.split("\nrun:").nth(1).unwrap();
    let recipe: Vec<&str> = run.lines().skip(1).take_while(|l| l.starts_with('\t')).collect();
    let record = recipe.iter().position(|l| l.contains("dsloc run") && l.contains("--record"));
    let replay = recipe.iter().position(|l| l.contains("dsloc replay"));
    assert!(matches!((record, replay), (Some(a), Some(b)) if a < b), "{recipe:?}");
}
