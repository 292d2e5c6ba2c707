//! Variants of a world file: the same scene with its texture thinned out, for the SIFT
//! experiments (fewer blobs, fewer features).

use super::ExperimentError;
use dsloc_hal::sim::world::World;
use std::path::Path;

/// A world file's text, read for variants.
#[derive(Debug, Clone)]
pub struct WorldText {
    /// The world as it is.
    pub world: World,
    pub text: String,
    /// The file, for messages.
    pub origin: String,
}

impl WorldText {
    pub fn read(path: &Path) -> Result<WorldText, ExperimentError> {
        // Loading first gives the world's own error (missing file, bad key) as it is.
        let world = World::load(path)?;
        let text = std::fs::read_to_string(path)
            .map_err(|source| ExperimentError::Io { path: path.to_path_buf(), source })?;
        Ok(WorldText { world, text, origin: path.display().to_string() })
    }

    /// The world with every texture's `features_per_m2` multiplied by `factor`.
    pub fn with_texture_scaled(&self, factor: f64) -> Result<World, ExperimentError> {
        if factor == 1.0 {
            return Ok(self.world.clone());
        }
        if !(factor.is_finite() && factor >= 0.0) {
            let reason = format!("texture factor {factor} must be a number ≥ 0");
            return Err(ExperimentError::BadParameter(reason));
        }
        let texture_error =
            |reason: String| ExperimentError::Texture { origin: self.origin.clone(), reason };
        let mut table: toml::Table =
            self.text.parse().map_err(|e: toml::de::Error| texture_error(e.to_string()))?;
        scale_key(&mut table, "features_per_m2", factor);
        let text = toml::to_string(&table).map_err(|e| texture_error(e.to_string()))?;
        Ok(World::from_toml_str(&text, &format!("{} (texture × {factor})", self.origin))?)
    }
}

/// Multiply every number under `key`, at any depth, by `factor`.
fn scale_key(table: &mut toml::Table, key: &str, factor: f64) {
    for (k, value) in table.iter_mut() {
        if k == key {
            match value {
                toml::Value::Integer(n) => *value = toml::Value::Float(*n as f64 * factor),
                toml::Value::Float(x) => *x *= factor,
                _ => {}
            }
        } else {
            scale_value(value, key, factor);
        }
    }
}

fn scale_value(value: &mut toml::Value, key: &str, factor: f64) {
    match value {
        toml::Value::Table(t) => scale_key(t, key, factor),
        toml::Value::Array(items) => items.iter_mut().for_each(|v| scale_value(v, key, factor)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn every_texture_is_scaled_and_nothing_else() {
        let text = r#"
            name = "t"
            [floor]
            pattern = "blobs"
            features_per_m2 = 40
            [[objects]]
            name = "wall"
            kind = "wall"
            polygon = [[1000, 500], [1000, -500]]
            closed = false
            top_mm = 2000
            texture = { pattern = "blobs", features_per_m2 = 120.0, seed = 3 }
            faces = [{ edge = 0, texture = { pattern = "blobs", features_per_m2 = 10 } }]
        "#;
        let world = World::from_toml_str(text, "t").unwrap();
        let w = WorldText { world, text: text.into(), origin: "t".into() };
        let mut table: toml::Table = text.parse().unwrap();
        scale_key(&mut table, "features_per_m2", 0.5);
        let floor = &table["floor"];
        assert_eq!(floor["features_per_m2"].as_float(), Some(20.0));
        let object = &table["objects"][0];
        assert_eq!(object["texture"]["features_per_m2"].as_float(), Some(60.0));
        assert_eq!(object["texture"]["seed"].as_integer(), Some(3));
        assert_eq!(object["faces"][0]["texture"]["features_per_m2"].as_float(), Some(5.0));
        assert!(w.with_texture_scaled(0.1).is_ok());
        assert!(w.with_texture_scaled(-1.0).is_err());
    }
}
