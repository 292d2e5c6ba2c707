//! The memory layout of the shared-memory types, as other languages see it: sizes, alignments,
//! field offsets (`std::mem::size_of`, `offset_of!`) against the tables of docs/ipc.md, against
//! the sizes stated in the Rust doc comments, and against the ctypes mirrors of
//! examples/python/dsloc_ipc.py (sizes, offsets and iceoryx2 type names).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::repo;
use dsloc::ipc::{
    FrameHeader, GoalRequest, PoseStamped, SensorReport, StatusReport, StepReport, IPC_VERSION,
};
use iceoryx2::prelude::ZeroCopySend;
use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of};
use std::path::{Path, PathBuf};
use std::process::Command;

/// One type's layout: measured in Rust, and as documented.
#[derive(Debug)]
struct Layout {
    name: &'static str,
    type_name: &'static str,
    size: usize,
    align: usize,
    documented_size: usize,
    /// (field, measured offset, documented offset)
    fields: Vec<(&'static str, usize, usize)>,
    /// The fields' sizes, in the same order.
    field_sizes: Vec<usize>,
}

/// The size of the field that `get` reads.
fn field_size<T, F>(_get: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

/// The iceoryx2 type name of `T` (what a port announces; other languages must match it).
#[allow(unsafe_code)]
fn type_name<T: ZeroCopySend>() -> &'static str {
    // SAFETY: `type_name` only returns the name given with `#[type_name]`; its contract (the
    // same layout in every language) is what this test checks.
    unsafe { <T as ZeroCopySend>::type_name() }
}

/// `layout!(Type, size, { field: documented offset, ... })`
macro_rules! layout {
    ($t:ty, $size:expr, { $($f:ident : $off:expr),* $(,)? }) => {
        Layout {
            name: stringify!($t),
            type_name: type_name::<$t>(),
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            documented_size: $size,
            fields: vec![$((stringify!($f), offset_of!($t, $f), $off)),*],
            field_sizes: vec![$(field_size(|t: &$t| &t.$f)),*],
        }
    };
}

/// The documented layouts (docs/ipc.md's tables).
fn layouts() -> Vec<Layout> {
    vec![
        layout!(PoseStamped, 136, {
            version: 0, flags: 4, sequence: 8, stamp_ns: 16, frame_id: 24,
            x_m: 40, y_m: 48, yaw_rad: 56, covariance: 64,
        }),
        layout!(SensorReport, 112, {
            valid: 0, support: 4, x_m: 8, y_m: 16, yaw_rad: 24, uncertainty: 32, time_ms: 40,
            failure: 48,
        }),
        layout!(StepReport, 368, {
            version: 0, flags: 4, step: 8, stamp_ns: 16, move_kind: 24, _reserved: 28,
            move_value: 32, odometry: 40, laser: 64, vision: 176, fused: 288, conflict: 312,
            frame_mass: 328, capture_ms: 344, localize_ms: 352, capture_to_publish_ms: 360,
        }),
        layout!(StatusReport, 176, {
            version: 0, state: 4, step: 8, stamp_ns: 16, poses: 24, faults: 32, has_goal: 40,
            goals_queued: 44, goal: 48, detail: 72, flags: 168, _reserved: 172,
        }),
        layout!(GoalRequest, 48, {
            version: 0, kind: 4, sequence: 8, x_m: 16, y_m: 24, yaw_rad: 32, use_yaw: 40,
            _reserved: 44,
        }),
        layout!(FrameHeader, 40, {
            version: 0, images: 4, seq: 8, stamp_ns: 16, second_stamp_ns: 24, width: 32,
            height: 36,
        }),
    ]
}

#[test]
fn sizes_and_offsets_are_the_documented_ones() {
    for l in layouts() {
        assert_eq!(l.size, l.documented_size, "size of {}", l.name);
        assert_eq!(l.align, 8, "alignment of {}", l.name);
        for (field, measured, documented) in &l.fields {
            assert_eq!(measured, documented, "offset of {}.{field}", l.name);
        }
        // Fields in declaration order, packed without padding, the last one ending at the end:
        // what the tables show is all there is.
        let mut end = 0;
        for ((field, offset, _), size) in l.fields.iter().zip(&l.field_sizes) {
            assert_eq!(*offset, end, "{}.{field}: padding before it", l.name);
            end = offset + size;
        }
        assert_eq!(end, l.size, "{}: padding at the end", l.name);
    }
    // The sizes of the arrays and nested structs, which the tables give as types.
    assert_eq!(size_of::<[u8; 16]>() + 24, offset_of!(PoseStamped, x_m));
    assert_eq!(offset_of!(StepReport, vision) - offset_of!(StepReport, laser), 112);
    assert_eq!(offset_of!(StatusReport, _reserved) + 4, size_of::<StatusReport>());
    assert_eq!(offset_of!(SensorReport, failure) + 64, size_of::<SensorReport>());
    assert_eq!(IPC_VERSION, 2, "a layout change bumps IPC_VERSION and the `_vN` type names");
}

#[test]
fn type_names_are_versioned_and_explicit() {
    let expected = [
        ("PoseStamped", "dsloc_PoseStamped_v1"),
        ("SensorReport", "dsloc_SensorReport_v1"),
        ("StepReport", "dsloc_StepReport_v1"),
        ("StatusReport", "dsloc_StatusReport_v2"),
        ("GoalRequest", "dsloc_GoalRequest_v1"),
        ("FrameHeader", "dsloc_FrameHeader_v1"),
    ];
    let got: Vec<(&str, &str)> = layouts().iter().map(|l| (l.name, l.type_name)).collect();
    assert_eq!(got, expected);
}

/// The size a Rust doc comment states for `ty` in `file` (`... #[repr(C)]`; N bytes.`).
fn doc_comment_size(file: &Path, ty: &str) -> Option<usize> {
    let text = std::fs::read_to_string(file).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let at = lines.iter().position(|l| l.starts_with(&format!("pub struct {ty} ")))?;
    lines[..at].iter().rev().take_while(|l| !l.trim().is_empty() && !l.starts_with('}')).find_map(
        |l| {
            let (_, rest) = l.split_once("`#[repr(C)]`; ")?;
            rest.split_whitespace().next()?.parse().ok()
        },
    )
}

#[test]
fn rust_doc_comments_state_the_real_sizes() {
    let files = [
        ("PoseStamped", "pose.rs"),
        ("SensorReport", "step.rs"),
        ("StepReport", "step.rs"),
        ("StatusReport", "status.rs"),
        ("GoalRequest", "goal.rs"),
        ("FrameHeader", "frame.rs"),
    ];
    let mut wrong = Vec::new();
    for l in layouts() {
        let file = files.iter().find(|f| f.0 == l.name).unwrap().1;
        let path = repo().join("src/ipc").join(file);
        match doc_comment_size(&path, l.name) {
            Some(n) if n == l.size => {}
            Some(n) => {
                wrong.push(format!("src/ipc/{file}: {} says {n} bytes, is {}", l.name, l.size))
            }
            None => wrong.push(format!("src/ipc/{file}: no size in the doc comment of {}", l.name)),
        }
    }
    assert!(wrong.is_empty(), "doc comments: {wrong:#?}");
}

/// The Python interpreter of `make pyvenv`, or the system's (dsloc_ipc.py needs only ctypes).
fn python() -> PathBuf {
    let venv = repo().join("target/pyvenv/bin/python");
    if venv.exists() {
        return venv;
    }
    match Command::new("python3").arg("--version").output() {
        Ok(o) if o.status.success() => PathBuf::from("python3"),
        _ => panic!("no Python: run `make pyvenv` (creates target/pyvenv) or install python3"),
    }
}

#[test]
fn python_ctypes_mirrors_match_the_rust_layout() {
    let script = repo().join("examples/python/dsloc_ipc.py");
    let out =
        Command::new(python()).arg(&script).env("PYTHONDONTWRITEBYTECODE", "1").output().unwrap();
    assert!(out.status.success(), "{}: {}", script.display(), String::from_utf8_lossy(&out.stderr));
    let py: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let all = layouts();
    let sensor = all.iter().find(|l| l.name == "SensorReport").unwrap();
    for l in &all {
        let t = &py[l.name];
        assert!(t.is_object(), "dsloc_ipc.py has no {}", l.name);
        assert_eq!(t["type_name"], l.type_name, "{}: type_name()", l.name);
        assert_eq!(t["size"], l.size, "{}: ctypes.sizeof", l.name);
        assert_eq!(t["align"], l.align, "{}: ctypes.alignment", l.name);
        let mut rust: BTreeMap<String, usize> = BTreeMap::new();
        for (f, off, _) in &l.fields {
            rust.insert(f.to_string(), *off);
            if l.name == "StepReport" && (*f == "laser" || *f == "vision") {
                for (sf, soff, _) in &sensor.fields {
                    rust.insert(format!("{f}.{sf}"), off + soff);
                }
            }
        }
        let python: BTreeMap<String, usize> = t["fields"]
            .as_object()
            .unwrap()
            .iter()
            .map(|(k, v)| (k.clone(), v.as_u64().unwrap() as usize))
            .collect();
        assert_eq!(python, rust, "{}: field names and offsets", l.name);
    }
}
