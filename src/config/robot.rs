//! On the robot (`devices.backend = "linux"`) the devices and the calibration must come from the
//! files: the built-in values are the simulator's, and a robot run on them would publish poses
//! that look right and are not. `config/robot.toml` (installed as /etc/dsloc/dsloc.toml) leaves
//! them out, so a fresh install is refused until they are filled in.

use super::{Problem, Purpose};

/// Keys a table must set on the robot, and where their values come from.
struct Required {
    table: &'static str,
    keys: &'static [&'static str],
    how: &'static str,
}

const INTRINSICS: &[&str] = &["width", "height", "fx", "fy", "cx", "cy", "distortion"];
const MOUNT: &[&str] = &["position_mm", "yaw_deg", "pitch_deg", "roll_deg"];

const REQUIRED: &[Required] = &[
    Required {
        table: "devices.laser_camera",
        keys: &["path"],
        how: "the laser camera's V4L2 device, e.g. /dev/v4l/by-id/...-video-index0 (`dsloc \
              probe` lists them)",
    },
    Required {
        table: "devices.stereo_left",
        keys: &["path"],
        how: "the left stereo camera's V4L2 device (`dsloc probe` lists them)",
    },
    Required {
        table: "devices.stereo_right",
        keys: &["path"],
        how: "the right stereo camera's V4L2 device (`dsloc probe` lists them)",
    },
    Required {
        table: "devices.wheel",
        keys: &["port"],
        how: "the wheel controller's serial port, e.g. /dev/serial/by-id/... (`dsloc probe` \
              lists them)",
    },
    Required {
        table: "calibration.laser.intrinsics",
        keys: INTRINSICS,
        how: "`dsloc calibrate camera --camera laser`",
    },
    Required {
        table: "calibration.laser.mount",
        keys: MOUNT,
        how: "`dsloc calibrate extrinsics` or `extrinsics-sequence` with the laser camera",
    },
    Required {
        table: "calibration.laser.laser_plane",
        keys: &["normal", "distance_mm"],
        how: "`dsloc calibrate laser`",
    },
    Required {
        table: "calibration.stereo",
        keys: &["rotation_right_from_left", "translation_right_from_left_mm", "rectified"],
        how: "`dsloc calibrate stereo`",
    },
    Required {
        table: "calibration.stereo.left",
        keys: INTRINSICS,
        how: "`dsloc calibrate stereo`",
    },
    Required {
        table: "calibration.stereo.right",
        keys: INTRINSICS,
        how: "`dsloc calibrate stereo`",
    },
    Required {
        table: "calibration.stereo.left_mount",
        keys: MOUNT,
        how: "`dsloc calibrate extrinsics` or `extrinsics-sequence` with the left camera",
    },
];

/// The keys of [`REQUIRED`] that `purpose` needs and `merged` (the file with its fragments
/// merged over it) leaves to the built-in defaults, a problem per table.
pub(super) fn unset_robot_keys(merged: &toml::Table, purpose: Purpose) -> Vec<Problem> {
    let needed = |r: &Required| match purpose {
        Purpose::Read => false,
        Purpose::Capture => r.table.starts_with("devices"),
        Purpose::Run => true,
    };
    REQUIRED
        .iter()
        .filter(|r| needed(r))
        .filter_map(|r| {
            let table = lookup(merged, r.table);
            let missing: Vec<&str> = r
                .keys
                .iter()
                .copied()
                .filter(|k| table.is_none_or(|t| !t.contains_key(*k)))
                .collect();
            if missing.is_empty() {
                return None;
            }
            let (key, reason) = if r.table.starts_with("devices") {
                (format!("{}.{}", r.table, missing.join(", ")), format!("not set: {}", r.how))
            } else {
                (
                    r.table.to_string(),
                    format!(
                        "{} not set: the built-in values are the simulator's; measure them with \
                         {} (docs/calibration.md) and include the fragment",
                        missing.join(", "),
                        r.how
                    ),
                )
            };
            Some(Problem { key, reason })
        })
        .collect()
}

/// The table at a dotted path.
fn lookup<'a>(root: &'a toml::Table, dotted: &str) -> Option<&'a toml::Table> {
    dotted.split('.').try_fold(root, |t, k| t.get(k)?.as_table())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn defaults() -> toml::Table {
        toml::Table::try_from(Config::default()).unwrap()
    }

    /// The list names every key of its tables in the defaults (of a device, only where it is:
    /// its timing and format have good defaults), and every calibration table is in it.
    #[test]
    fn every_calibration_key_and_every_device_path_is_required() {
        let defaults = defaults();
        for r in REQUIRED {
            let table = lookup(&defaults, r.table).unwrap();
            let mut leaves: Vec<&str> =
                table.iter().filter(|(_, v)| !v.is_table()).map(|(k, _)| k.as_str()).collect();
            let mut keys = r.keys.to_vec();
            if r.table.starts_with("devices") {
                leaves.retain(|k| keys.contains(k));
            }
            leaves.sort_unstable();
            keys.sort_unstable();
            assert_eq!(leaves, keys, "{}", r.table);
        }
        // Every table under [calibration] that holds values.
        fn tables(t: &toml::Table, at: String, out: &mut Vec<String>) {
            if t.values().any(|v| !v.is_table()) {
                out.push(at.clone());
            }
            for (k, v) in t {
                if let Some(sub) = v.as_table() {
                    tables(sub, format!("{at}.{k}"), out);
                }
            }
        }
        let mut calibration = Vec::new();
        tables(lookup(&defaults, "calibration").unwrap(), "calibration".into(), &mut calibration);
        for table in calibration {
            assert!(REQUIRED.iter().any(|r| r.table == table), "{table} is not required");
        }
    }

    #[test]
    fn a_file_that_sets_everything_has_no_unset_keys() {
        assert_eq!(unset_robot_keys(&defaults(), Purpose::Run), []);
    }

    #[test]
    fn an_empty_file_names_what_each_purpose_needs() {
        let empty = toml::Table::new();
        let keys = |purpose| -> Vec<String> {
            unset_robot_keys(&empty, purpose).into_iter().map(|p| p.key).collect()
        };
        let run = keys(Purpose::Run);
        assert_eq!(run.len(), REQUIRED.len());
        assert!(run.contains(&"devices.wheel.port".into()), "{run:?}");
        assert!(run.contains(&"calibration.laser.laser_plane".into()), "{run:?}");
        // Capturing the calibration views needs the devices, not the calibration.
        let capture = keys(Purpose::Capture);
        assert_eq!(capture.len(), 4, "{capture:?}");
        assert!(capture.iter().all(|k| k.starts_with("devices.")), "{capture:?}");
        assert_eq!(keys(Purpose::Read), Vec::<String>::new());
    }

    #[test]
    fn a_partly_set_table_names_the_keys_left() {
        let mut t = defaults();
        let plane = t
            .get_mut("calibration")
            .and_then(|c| c.get_mut("laser"))
            .and_then(|l| l.get_mut("laser_plane"))
            .and_then(toml::Value::as_table_mut)
            .unwrap();
        plane.remove("distance_mm");
        let problems = unset_robot_keys(&t, Purpose::Run);
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].key, "calibration.laser.laser_plane");
        assert!(problems[0].reason.starts_with("distance_mm not set"), "{}", problems[0]);
        assert!(problems[0].reason.contains("dsloc calibrate laser"), "{}", problems[0]);
    }
}
