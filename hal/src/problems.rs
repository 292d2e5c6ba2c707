//! Validation of configuration tables: every problem names its full key path, so the user can
//! fix the file in one pass.

/// Problems found in one configuration table, each as (key path, reason).
#[derive(Debug, Default)]
pub struct Problems {
    prefix: String,
    found: Vec<(String, String)>,
}

impl Problems {
    /// Collect the problems of the table at `prefix` (e.g. `"sim.laser"`; `""` at top level).
    pub fn new(prefix: &str) -> Self {
        Problems { prefix: prefix.to_string(), found: Vec::new() }
    }

    /// The full key path of `name` in this table.
    pub fn key(&self, name: &str) -> String {
        if self.prefix.is_empty() {
            name.to_string()
        } else {
            format!("{}.{name}", self.prefix)
        }
    }

    /// Record `reason` against `name`.
    pub fn add(&mut self, name: &str, reason: impl Into<String>) {
        let key = self.key(name);
        self.found.push((key, reason.into()));
    }

    /// Record `reason` against `name` unless `ok`.
    pub fn check(&mut self, name: &str, ok: bool, reason: impl Into<String>) {
        if !ok {
            self.add(name, reason);
        }
    }

    /// Record `reason` against `name` unless every value is finite; whether they all are.
    pub fn finite(&mut self, name: &str, values: &[f64]) -> bool {
        let ok = values.iter().all(|v| v.is_finite());
        self.check(name, ok, "must be a finite number");
        ok
    }

    /// Take over problems found elsewhere, their keys already complete.
    pub fn extend(&mut self, found: Vec<(String, String)>) {
        self.found.extend(found);
    }

    /// Whether nothing was found so far.
    pub fn is_empty(&self) -> bool {
        self.found.is_empty()
    }

    /// Everything found, in the order found.
    pub fn into_vec(self) -> Vec<(String, String)> {
        self.found
    }
}

/// Problems as one line, for an error message: `key: reason; key: reason`.
pub fn joined(problems: &[(String, String)]) -> String {
    problems.iter().map(|(k, r)| format!("{k}: {r}")).collect::<Vec<_>>().join("; ")
}

#[cfg(test)]
mod tests {
    use super::Problems;

    #[test]
    fn keys_carry_the_prefix() {
        let mut p = Problems::new("sim.laser");
        p.check("seed", true, "fine");
        p.check("noise_sigma", false, "must be ≥ 0");
        let mut top = Problems::new("");
        top.add("name", "missing");
        assert_eq!(p.into_vec(), vec![("sim.laser.noise_sigma".into(), "must be ≥ 0".into())]);
        assert_eq!(top.into_vec(), vec![("name".into(), "missing".into())]);
    }
}
