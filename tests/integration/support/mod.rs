//! Shared by the integration tests: the repository, the `dsloc` binary, a temporary folder, an
//! iceoryx2 prefix of one test, the lab world and its route, TOML edits; and by some of them
//! only, the modules below. Statistics: `dsloc::stats`.
#![allow(dead_code)] // each test uses its own part
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

pub mod calibration;
pub mod carmen;
pub mod daemon;
pub mod fuzz;
pub mod pyvenv;
mod temp;

pub use temp::{temp_dir, TestDir};

use dsloc_hal::Pose2;
use rand::Rng;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, MutexGuard, OnceLock};

/// The repository's root (the root crate's folder), where cargo runs the tests.
pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The `dsloc` binary of this build, to be run from the repository's root.
pub fn dsloc_command() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_dsloc"));
    command.current_dir(repo());
    command
}

/// `dsloc ARGS`, run from the repository's root, its output kept.
pub fn dsloc(args: &[&str]) -> Output {
    dsloc_command().args(args).output().unwrap()
}

/// Output bytes as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// One daemon at a time in this process: held by every test that runs the daemon (its loop
/// in-process or the binary), for as long as it runs. The machine has two cores, and the timing
/// assertions (watchdog, shutdown latency) hold better without other daemons rendering beside
/// them; in the one integration binary the daemon tests of all modules share the process.
/// The tests run in the order of their names, so the `daemon_*` modules' tests mostly wait for
/// each other rather than run beside other modules'.
pub fn one_at_a_time() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// An iceoryx2 prefix `{tag}_{pid}_{t}_{n}_` no other test uses: the process id and `t` (the
/// nanoseconds of the clock when the process first asked) keep it apart from other runs, also
/// from the shared memory of an earlier run killed with the same process id; `n` from the other
/// tests of this process (the modules of the one binary).
pub fn unique_prefix(tag: &str) -> String {
    static START: OnceLock<u32> = OnceLock::new();
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let t = START.get_or_init(|| {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos()
    });
    format!("{tag}_{}_{t}_{}_", std::process::id(), NEXT.fetch_add(1, Ordering::Relaxed))
}

/// An iceoryx2 prefix of [`unique_prefix`] whose shared memory is removed when it is dropped
/// (after the test's processes and nodes: declare it first): `*.global_mgmt`, which iceoryx2
/// keeps per prefix, and whatever a node that did not end cleanly left.
#[derive(Debug)]
pub struct Prefix(String);

impl Prefix {
    pub fn new(tag: &str) -> Prefix {
        Prefix(unique_prefix(tag))
    }

    /// The files in `/dev/shm` of this prefix.
    pub fn shared_memory(&self) -> Vec<String> {
        let Ok(entries) = std::fs::read_dir("/dev/shm") else { return Vec::new() };
        entries
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|name| name.starts_with(&self.0))
            .collect()
    }
}

impl std::ops::Deref for Prefix {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl Drop for Prefix {
    fn drop(&mut self) {
        for name in self.shared_memory() {
            let _ = std::fs::remove_file(Path::new("/dev/shm").join(name));
        }
    }
}

/// The lab route (config/worlds/lab.toml): `'T'` translate mm, `'R'` rotate degrees.
pub const ROUTE: [(char, f64); 20] = [
    ('T', 700.0),
    ('T', 500.0),
    ('R', 20.0),
    ('R', 40.0),
    ('R', 30.0),
    ('T', 600.0),
    ('T', 400.0),
    ('R', 30.0),
    ('R', 30.0),
    ('R', 30.0),
    ('T', 500.0),
    ('T', 700.0),
    ('R', 20.0),
    ('R', 40.0),
    ('R', 30.0),
    ('T', 400.0),
    ('T', 600.0),
    ('R', 30.0),
    ('R', 30.0),
    ('R', 30.0),
];

/// The motion of one route step.
pub fn motion_of(step: (char, f64)) -> Pose2 {
    match step {
        ('T', mm) => Pose2::new(mm, 0.0, 0.0),
        (_, deg) => Pose2::new(0.0, 0.0, deg.to_radians()),
    }
}

/// Odometry of `motion` as a slipping base reports it: 3 % of the distance per axis, 1.5°.
pub fn odometry(motion: &Pose2, rng: &mut impl Rng) -> Pose2 {
    dsloc::experiment::route::OdometryNoise::default().guess(motion, rng)
}

pub fn lab_path() -> PathBuf {
    repo().join("config/worlds/lab.toml")
}

/// The lab world file's text, for variants.
pub fn lab_text() -> String {
    std::fs::read_to_string(lab_path()).unwrap()
}

/// `text` with every number after `key` (e.g. `"features_per_m2 = "`) mapped by `f`.
pub fn substitute(text: &str, key: &str, f: impl Fn(f64) -> f64) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(key) {
        let (head, tail) = rest.split_at(at + key.len());
        out.push_str(head);
        let end = tail.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(tail.len());
        let n: f64 = tail[..end].parse().unwrap();
        out.push_str(&format!("{:.3}", f(n)));
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}
