//! The systemd files in `systemd/`: the unit passes `systemd-analyze verify` without a warning,
//! its exposure score stays low, and the sysusers and tmpfiles snippets parse and do what the
//! unit expects. These tests need systemd's tools (Debian package `systemd`, which `make deps`
//! installs); without them they fail, they do not skip.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::repo;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::PathBuf;
use std::process::{Command, Output};

fn systemd_file(name: &str) -> PathBuf {
    repo().join("systemd").join(name)
}

/// `tool` from PATH, or a failed test saying how to get it.
fn tool(name: &str) -> PathBuf {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/bin", "/bin"].map(PathBuf::from))
        .map(|dir| dir.join(name))
        .find(|p| p.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0))
        .unwrap_or_else(|| {
            panic!(
                "{name} not found in PATH: these tests need systemd's tools; on Debian 12 \
                 install the package `systemd` (apt-get install systemd, or `make deps`)"
            )
        })
}

fn run(cmd: &mut Command) -> Output {
    cmd.env("SYSTEMD_LOG_COLOR", "0").env("SYSTEMD_PAGER", "cat");
    cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"))
}

fn shown(o: &Output) -> String {
    format!(
        "status: {}\n--- stdout\n{}--- stderr\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The unit as installed, in a temp folder, with the daemon's path replaced by the binary
/// under test (verify checks that every Exec*= command exists).
fn unit_copy() -> (tempfile::TempDir, PathBuf) {
    let text = std::fs::read_to_string(systemd_file("dsloc.service")).unwrap();
    assert!(text.contains("/usr/local/bin/dsloc "), "the unit names /usr/local/bin/dsloc");
    let text = text.replace("/usr/local/bin/dsloc", env!("CARGO_BIN_EXE_dsloc"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dsloc.service");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

/// `Key=value` assignments of the unit, in order.
fn assignments(key: &str) -> Vec<String> {
    let text = std::fs::read_to_string(systemd_file("dsloc.service")).unwrap();
    text.lines()
        .filter_map(|l| l.trim().strip_prefix(key)?.strip_prefix('=').map(str::to_string))
        .collect()
}

#[test]
fn the_unit_verifies_without_warnings() {
    let (_dir, unit) = unit_copy();
    let o = run(Command::new(tool("systemd-analyze")).args([
        "verify",
        "--man=no",
        "--recursive-errors=no",
        unit.to_str().unwrap(),
    ]));
    assert!(o.status.success(), "systemd-analyze verify failed:\n{}", shown(&o));
    // verify exits 0 even on warnings ("Unknown key", "Failed to parse", ...); any line about
    // our unit is one.
    let all =
        format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let about_us: Vec<&str> = all.lines().filter(|l| l.contains("dsloc")).collect();
    assert!(about_us.is_empty(), "systemd-analyze verify warns about the unit:\n{}", shown(&o));
}

#[test]
fn the_unit_is_well_hardened() {
    let (_dir, unit) = unit_copy();
    let o = run(Command::new(tool("systemd-analyze")).args([
        "security",
        "--offline=yes",
        "--no-pager",
        unit.to_str().unwrap(),
    ]));
    assert!(o.status.success(), "systemd-analyze security failed:\n{}", shown(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out
        .lines()
        .find(|l| l.contains("Overall exposure level"))
        .unwrap_or_else(|| panic!("no exposure level in the output:\n{}", shown(&o)));
    let score: f64 = line
        .split(':')
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("cannot read the score in {line:?}"));
    println!("{line}");
    // docs/systemd.md gives 0.6 (systemd 252); a change that loosens the unit shows here.
    assert!(score <= 1.0, "exposure {score} > 1.0:\n{}", shown(&o));
}

#[test]
fn the_unit_speaks_notify_and_shares_the_iceoryx2_root() {
    assert_eq!(assignments("Type"), ["notify"]);
    assert_eq!(assignments("NotifyAccess"), ["main"]);
    assert!(!assignments("WatchdogSec").is_empty());
    // iceoryx2's root is fixed at /tmp/iceoryx2: the private /tmp must not hide it, and the
    // tmpfiles snippet must create it for the daemon's user.
    assert_eq!(assignments("BindPaths"), ["/tmp/iceoryx2"]);
    let tmpfiles = std::fs::read_to_string(systemd_file("dsloc.tmpfiles")).unwrap();
    assert!(tmpfiles.lines().any(|l| l.split_whitespace().collect::<Vec<_>>()
        == ["d", "/tmp/iceoryx2", "0750", "dsloc", "dsloc", "-"]));
    // Nothing may hide /dev/shm, iceoryx2's segments, or give the unit its own user.
    assert!(assignments("DynamicUser").iter().all(|v| v == "no"));
    assert!(assignments("InaccessiblePaths").iter().all(|v| !v.contains("/dev/shm")));
}

#[test]
fn the_sysusers_snippet_parses_and_creates_the_user() {
    let root = tempfile::tempdir().unwrap();
    let file = systemd_file("dsloc.sysusers");
    let o = run(Command::new(tool("systemd-sysusers"))
        .arg("--dry-run")
        .arg(format!("--root={}", root.path().display()))
        .arg(&file));
    assert!(o.status.success(), "systemd-sysusers --dry-run failed:\n{}", shown(&o));
    let all =
        format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(
        all.lines().all(|l| !l.contains("dsloc.sysusers")),
        "systemd-sysusers complains about the file:\n{}",
        shown(&o)
    );
    assert!(all.contains("Creating user 'dsloc'"), "{}", shown(&o));
    let text = std::fs::read_to_string(&file).unwrap();
    for group in ["video", "dialout"] {
        assert!(
            text.lines().any(|l| l.split_whitespace().collect::<Vec<_>>() == ["m", "dsloc", group]),
            "dsloc must be a member of {group}"
        );
    }
}

#[test]
fn the_tmpfiles_snippet_creates_the_iceoryx2_root_for_dsloc() {
    // A root whose user database maps dsloc to whoever runs the test, so that the chown
    // succeeds without privileges.
    let root = tempfile::tempdir().unwrap();
    let meta = root.path().metadata().unwrap();
    let (uid, gid) = (meta.uid(), meta.gid());
    let etc = root.path().join("etc");
    std::fs::create_dir(&etc).unwrap();
    std::fs::write(etc.join("passwd"), format!("dsloc:x:{uid}:{gid}::/var/lib/dsloc:/bin/false\n"))
        .unwrap();
    std::fs::write(etc.join("group"), format!("dsloc:x:{gid}:\n")).unwrap();
    let o = run(Command::new(tool("systemd-tmpfiles"))
        .arg("--create")
        .arg(format!("--root={}", root.path().display()))
        .arg(systemd_file("dsloc.tmpfiles")));
    assert!(o.status.success(), "systemd-tmpfiles --create failed:\n{}", shown(&o));
    assert!(o.stderr.is_empty(), "systemd-tmpfiles complains:\n{}", shown(&o));
    for dir in ["tmp/iceoryx2", "tmp/iceoryx2/nodes", "tmp/iceoryx2/services"] {
        let m = root.path().join(dir).metadata().unwrap();
        assert!(m.is_dir(), "{dir}");
        assert_eq!(m.permissions().mode() & 0o7777, 0o750, "{dir}");
        assert_eq!((m.uid(), m.gid()), (uid, gid), "{dir}");
    }
}
