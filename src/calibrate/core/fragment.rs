//! The one writer of configuration fragments: comment lines that say where the values came
//! from, then a value as the TOML table at a key path (e.g. `calibration.stereo`).

use serde::ser::{Serialize, SerializeMap, Serializer};

/// `header` (comment lines, each ending in a newline), then `value` as the table at `path`.
pub fn toml_fragment<T: Serialize + ?Sized>(
    header: &str,
    path: &[&str],
    value: &T,
) -> Result<String, toml::ser::Error> {
    Ok(format!("{header}{}", toml::to_string(&AtPath { path, value })?))
}

/// `value` nested in one table per key of `path`. A struct's keys keep their order (a
/// `toml::Table` of it would sort them).
struct AtPath<'a, T: ?Sized> {
    path: &'a [&'a str],
    value: &'a T,
}

impl<T: Serialize + ?Sized> Serialize for AtPath<'_, T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let Some((key, rest)) = self.path.split_first() else {
            return self.value.serialize(serializer);
        };
        let mut map = serializer.serialize_map(Some(1))?;
        map.serialize_entry(key, &AtPath { path: rest, value: self.value })?;
        map.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Mount {
        yaw_deg: f64,
        position_mm: [f64; 2],
    }

    #[test]
    fn the_value_goes_under_its_key_path_with_its_keys_in_order() {
        let mount = Mount { yaw_deg: 1.5, position_mm: [2.0, 3.0] };
        let text = toml_fragment("# made here\n\n", &["calibration", "laser", "mount"], &mount);
        assert_eq!(
            text.unwrap(),
            "# made here\n\n[calibration.laser.mount]\nyaw_deg = 1.5\nposition_mm = [2.0, 3.0]\n"
        );
    }
}
