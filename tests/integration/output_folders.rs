//! Every command that writes creates the folders it writes into, says once what it wrote, and
//! fails at once, naming the folder, when a folder cannot be made (here: a parent is a regular
//! file, which stops root too) — before any device, simulator, trial or input is touched.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests fail by panicking

use crate::support::{dsloc_command, one_at_a_time, Prefix};
use std::path::{Path, PathBuf};
use std::process::Output;

/// `dsloc ARGS` from the repository's root, logs at their default level (`DSLOC_LOG` unset).
fn plain(args: &[&str]) -> Output {
    dsloc_command().args(args).env_remove("DSLOC_LOG").output().unwrap()
}

/// The standard output of a run that must succeed.
fn stdout_of(o: &Output, what: &str) -> String {
    assert!(o.status.success(), "{what}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The one `dsloc: wrote PATH (...)` line naming `path`.
fn wrote_line<'a>(stdout: &'a str, path: &str) -> &'a str {
    let lines: Vec<&str> =
        stdout.lines().filter(|l| l.starts_with(&format!("dsloc: wrote {path} ("))).collect();
    assert_eq!(lines.len(), 1, "one line saying {path} was written:\n{stdout}");
    lines[0]
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A temporary folder with a regular file `blocker` in it.
fn with_blocker() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let blocker = tmp.path().join("blocker");
    std::fs::write(&blocker, "a file, not a folder").unwrap();
    (tmp, blocker)
}

/// The command failed with exactly the error that `folder` (under the file `blocker`) cannot
/// be made, and nothing else on either stream: no log line, no step, no progress.
fn assert_fails_fast(o: &Output, folder: &Path, blocker: &Path, what: &str) {
    assert_eq!(o.status.code(), Some(1), "{what}: {}", String::from_utf8_lossy(&o.stderr));
    let expected = format!(
        "dsloc: error: {}: cannot create the folder: {} is a file\n",
        folder.display(),
        blocker.display()
    );
    assert_eq!(String::from_utf8_lossy(&o.stderr), expected, "{what}");
    assert_eq!(String::from_utf8_lossy(&o.stdout), "", "{what}: printed before failing");
}

#[test]
fn run_creates_the_folders_of_its_recording_and_maps_and_calibrate_errors_its_fragment() {
    let _one = one_at_a_time();
    let tmp = tempfile::tempdir().unwrap();
    let record = tmp.path().join("a/b/run.mcap");
    let maps = tmp.path().join("c/d/maps");
    let prefix = Prefix::new("dsloc_out_run");
    let args = ["run", "--config", "config/sim.toml", "--max-steps", "3", "--speedup", "20"];
    let mut args = args.to_vec();
    args.extend(["--ipc-prefix", &*prefix, "--record", s(&record), "--maps", s(&maps)]);
    let out = stdout_of(&plain(&args), "run");
    let line = wrote_line(&out, s(&record));
    assert!(line.contains("(3 steps, ") && line.ends_with(" MB)"), "{line}");
    assert!(std::fs::metadata(&record).unwrap().len() > 100_000, "a recording of 3 steps");
    let line = wrote_line(&out, &format!("{}/", maps.display()));
    assert!(line.contains("/ (4 files, "), "{line}");
    for name in ["map.png", "map.svg", "laser.ply", "features.ply"] {
        assert!(maps.join(name).is_file(), "{name}");
    }
    // The 2 moves of the recording are enough for a fit.
    let fragment = tmp.path().join("e/f/errors.toml");
    let args = ["calibrate-errors", "--recording", s(&record), "--out", s(&fragment)];
    let out = stdout_of(&plain(&args), "calibrate-errors");
    wrote_line(&out, s(&fragment));
    assert!(std::fs::read_to_string(&fragment).unwrap().contains("[fusion"));
}

#[test]
fn run_with_an_output_it_cannot_create_opens_no_device_and_no_shared_memory() {
    let _one = one_at_a_time();
    let (tmp, blocker) = with_blocker();
    let prefix = Prefix::new("dsloc_out_fail");
    let run = ["run", "--config", "config/sim.toml", "--ipc-prefix", &*prefix];
    for (flag, output, folder) in [
        ("--record", blocker.join("sub/run.mcap"), blocker.join("sub")),
        ("--maps", blocker.join("sub/maps"), blocker.join("sub/maps")),
    ] {
        let mut args = run.to_vec();
        args.extend([flag, s(&output)]);
        let o = plain(&args);
        // No "devices open" log, no step header: the error is all there is.
        assert_fails_fast(&o, &folder, &blocker, flag);
        assert_eq!(prefix.shared_memory(), Vec::<String>::new(), "{flag}");
    }
    // A recording that names a folder.
    let o = plain(&[&run[..], &["--record", s(tmp.path())]].concat());
    assert_eq!(o.status.code(), Some(1));
    let expected =
        format!("dsloc: error: {}: is a folder; give a file name\n", tmp.path().display());
    assert_eq!(String::from_utf8_lossy(&o.stderr), expected);
    assert_eq!(String::from_utf8_lossy(&o.stdout), "");
    assert_eq!(prefix.shared_memory(), Vec::<String>::new());
}

/// Each command with an output under SUB, a folder that cannot be made; MISSING is a folder
/// that does not exist (input images, a recording): the output is checked before it is read.
const FAILING: [&str; 17] = [
    "experiment overlap --out SUB",
    "calibrate-errors --trials 3 --out SUB/e.toml",
    "calibrate-errors --recording MISSING/run.mcap --out SUB/e.toml",
    "calibrate stereo --images MISSING --board 9x6 --square 30 --out SUB/s.toml",
    "calibrate camera --images MISSING --board 9x6 --square 30 --out SUB/c.toml",
    "calibrate laser --images MISSING --board 9x6 --square 30 --out SUB/l.toml",
    "calibrate extrinsics --images MISSING --board 9x6 --square 30 --board-pose 1000,0,300,0,0,0 \
     --out SUB/x.toml",
    "calibrate extrinsics-sequence --images MISSING --board 9x6 --square 30 --out SUB/q.toml",
    "calibrate sim-views --out SUB",
    "calibrate sim-views --camera laser --out SUB",
    "calibrate sim-sequence --out SUB",
    "capture --config config/sim.toml --views 1 --interval-s 0 --calibration SUB",
    "capture --config config/sim.toml --moves R15 --interval-s 0 --calibration SUB",
    "sim render --pose 0,0,0 --out SUB",
    "sim route --moves T500 --speedup 50 --maps SUB",
    "sim pairs --steps 1 --out SUB/p.jsonl",
    "scanmatch --carmen tests/data/intel-cycle.log --out SUB/t.tum",
];

#[test]
fn every_other_command_stops_at_an_output_folder_it_cannot_create() {
    let (tmp, blocker) = with_blocker();
    let sub = blocker.join("sub");
    let missing = tmp.path().join("no-such-folder");
    for command in FAILING {
        let command = command.replace("SUB", s(&sub)).replace("MISSING", s(&missing));
        let args: Vec<&str> = command.split_whitespace().collect();
        assert_fails_fast(&plain(&args), &sub, &blocker, &command);
    }
    // Each of scanmatch's other outputs; the good trajectory is not written either.
    let good = tmp.path().join("traj.tum");
    let log = "tests/data/intel-cycle.log";
    for flag in ["--reference-out", "--odometry-out", "--pairs-out"] {
        let bad = sub.join("x");
        let args = ["scanmatch", "--carmen", log, "--out", s(&good), flag, s(&bad)];
        assert_fails_fast(&plain(&args), &sub, &blocker, flag);
        assert!(!good.exists(), "{flag}: wrote the trajectory before failing");
    }
}

#[test]
fn experiment_creates_its_out_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a/b");
    let args = ["experiment", "overlap", "--trials", "1", "--steps", "1", "--levels", "1"];
    let out = stdout_of(&plain(&[&args[..], &["--out", s(&dir)]].concat()), "experiment");
    for name in ["overlap.csv", "overlap.png"] {
        wrote_line(&out, s(&dir.join(name)));
        assert!(dir.join(name).is_file(), "{name}");
    }
}

#[test]
fn sim_render_route_and_pairs_create_their_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let render = tmp.path().join("render/deep");
    let out =
        stdout_of(&plain(&["sim", "render", "--pose", "0,0,0", "--out", s(&render)]), "render");
    assert!(wrote_line(&out, &format!("{}/", render.display())).contains("(5 images, "), "{out}");
    assert!(render.join("top.png").is_file());

    let maps = tmp.path().join("route/maps");
    let args = ["sim", "route", "--moves", "T500", "--speedup", "50", "--maps", s(&maps)];
    let out = stdout_of(&plain(&args), "route");
    wrote_line(&out, &format!("{}/", maps.display()));
    assert!(maps.join("maps.png").is_file());

    let pairs = tmp.path().join("pairs/deep/pairs.jsonl");
    let args = ["sim", "pairs", "--steps", "1", "--out", s(&pairs)];
    let out = stdout_of(&plain(&args), "pairs");
    assert!(wrote_line(&out, s(&pairs)).contains("(1 pair, "), "{out}");
    assert_eq!(std::fs::read_to_string(&pairs).unwrap().lines().count(), 1);
}

#[test]
fn scanmatch_creates_the_folders_of_all_its_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let paths: Vec<PathBuf> = ["a/traj.tum", "b/ref.tum", "c/odo.tum", "d/pairs.jsonl"]
        .iter()
        .map(|p| tmp.path().join(p))
        .collect();
    let args = [
        "scanmatch",
        "--carmen",
        "tests/data/intel-cycle.log",
        "--out",
        s(&paths[0]),
        "--reference-out",
        s(&paths[1]),
        "--odometry-out",
        s(&paths[2]),
        "--pairs-out",
        s(&paths[3]),
    ];
    let out = stdout_of(&plain(&args), "scanmatch");
    for (path, what) in paths.iter().zip(["2 poses", "2 poses", "2 poses", "1 pair"]) {
        let line = wrote_line(&out, s(path));
        assert!(line.contains(&format!("({what}, ")), "{line}");
        assert!(path.is_file());
    }
}

#[test]
fn capture_creates_its_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("session/one");
    let args = ["capture", "--config", "config/sim.toml", "--views", "1", "--interval-s", "0"];
    let out = stdout_of(&plain(&[&args[..], &["--calibration", s(&dir)]].concat()), "capture");
    let line = wrote_line(&out, &format!("{}/", dir.display()));
    assert!(line.contains("(1 view, 4 images, "), "{line}");
    for folder in ["left", "right", "off", "on"] {
        assert!(dir.join(folder).join("000.png").is_file(), "{folder}");
    }
    // A rotation sequence, with its poses.
    let dir = tmp.path().join("session/turns");
    let args = ["capture", "--config", "config/sim.toml", "--moves", "R15", "--interval-s", "0"];
    let out = stdout_of(&plain(&[&args[..], &["--calibration", s(&dir)]].concat()), "capture");
    let line = wrote_line(&out, &format!("{}/", dir.display()));
    assert!(line.contains("(2 views, 8 images and poses.csv, "), "{line}");
    assert_eq!(std::fs::read_to_string(dir.join("poses.csv")).unwrap().lines().count(), 3);
}

#[test]
fn calibration_views_and_fragments_create_their_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let stereo = tmp.path().join("views/stereo");
    let out = stdout_of(&plain(&["calibrate", "sim-views", "--out", s(&stereo)]), "sim-views");
    let line = wrote_line(&out, &format!("{}/", stereo.display()));
    assert!(line.contains("(12 views, 24 images, "), "{line}");
    assert!(stereo.join("right/011.png").is_file());
    let views = tmp.path().join("views/laser");
    let args = ["calibrate", "sim-views", "--camera", "laser", "--out", s(&views)];
    let out = stdout_of(&plain(&args), "sim-views");
    assert!(wrote_line(&out, &format!("{}/", views.display())).contains(" views, "), "{out}");
    let board = ["--board", "9x6", "--square", "30"];
    for command in ["laser", "camera"] {
        let fragment = tmp.path().join(format!("fragments/{command}/out.toml"));
        let args =
            [&["calibrate", command, "--images", s(&views)][..], &board, &["--out", s(&fragment)]]
                .concat();
        let out = stdout_of(&plain(&args), command);
        wrote_line(&out, s(&fragment));
        assert!(fragment.is_file(), "{command}");
    }
    let sequence = tmp.path().join("sequence/left");
    let args = ["calibrate", "sim-sequence", "--moves", "R15", "--out", s(&sequence)];
    let out = stdout_of(&plain(&args), "sim-sequence");
    let line = wrote_line(&out, &format!("{}/", sequence.display()));
    assert!(line.contains("(2 images and poses.csv, "), "{line}");
    assert!(sequence.join("poses.csv").is_file());
}
