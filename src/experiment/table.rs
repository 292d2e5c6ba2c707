//! Plain CSV files and aligned text tables (the values are numbers and simple names, so
//! nothing needs quoting beyond a check).

use super::ExperimentError;
use std::path::Path;

/// Rows under a header, all of the header's width.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn new(header: &[&str]) -> Table {
        Table { header: header.iter().map(|h| h.to_string()).collect(), rows: Vec::new() }
    }

    pub fn push(&mut self, row: Vec<String>) {
        self.rows.push(row);
    }

    /// The CSV text; a cell with a comma, quote or line break is quoted.
    pub fn csv(&self) -> String {
        let cell = |c: &String| {
            if c.contains([',', '"', '\n']) {
                format!("\"{}\"", c.replace('"', "\"\""))
            } else {
                c.clone()
            }
        };
        let line = |r: &Vec<String>| r.iter().map(cell).collect::<Vec<_>>().join(",") + "\n";
        std::iter::once(&self.header).chain(&self.rows).map(line).collect()
    }

    pub fn write_csv(&self, path: &Path) -> Result<(), ExperimentError> {
        std::fs::write(path, self.csv())
            .map_err(|source| ExperimentError::Io { path: path.to_path_buf(), source })
    }

    /// The table as text, columns right-aligned and separated by `" | "`.
    pub fn text(&self) -> String {
        let widths: Vec<usize> = (0..self.header.len())
            .map(|k| {
                let cells = std::iter::once(&self.header).chain(&self.rows);
                cells.map(|r| r.get(k).map_or(0, |c| c.chars().count())).max().unwrap_or(0)
            })
            .collect();
        let line = |r: &Vec<String>| {
            let cells = r.iter().zip(&widths).map(|(c, w)| format!("{c:>w$}"));
            cells.collect::<Vec<_>>().join(" | ") + "\n"
        };
        std::iter::once(&self.header).chain(&self.rows).map(line).collect()
    }
}

/// A number for a CSV cell: empty when not finite.
pub fn cell(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_text() {
        let mut t = Table::new(&["a", "bb"]);
        t.push(vec!["1".into(), "x,y".into()]);
        assert_eq!(t.csv(), "a,bb\n1,\"x,y\"\n");
        assert_eq!(t.text(), "a |  bb\n1 | x,y\n");
        assert_eq!(cell(f64::NAN, 2), "");
        assert_eq!(cell(1.234, 2), "1.23");
    }
}
