//! What a calibration writes: the configuration fragment (TOML with comments) and the summary
//! table.

use super::fit::{Bin, Calibration, ModelFit};
use super::Samples;
use crate::experiment::table::Table;
use crate::fusion::{ErrorModel, SensorModel};

/// The fragment: `[sim] world`, `[fusion.laser]`, `[fusion.vision]` (and their `_on_rotation`
/// tables when fitted), `[laser.uncertainty]`,
/// `[vision.uncertainty]`, each number with where it comes from; `date` as `YYYY-MM-DD`.
pub fn fragment(cal: &Calibration, samples: &Samples, date: &str) -> String {
    let r = &cal.rule;
    let world = toml::Value::String(samples.world.display().to_string());
    let mut s = comment(&format!(
        "Error models and uncertainty tables fitted by `dsloc calibrate-errors` on {date}, from \
         {}.",
        samples.source
    ));
    s += &format!(
        "#\n\
         # Error models (paper, Steps 3-4): estimate - truth ~ N(mean, sigma) per axis: the median\n\
         # and 1.4826 x the median absolute deviation (robust to the tail of wrong matches, which\n\
         # U accounts for) over the moves where the sensor gave evidence in the nominal\n\
         # condition (full laser profile, the world's own texture), less those the fusion's gate\n\
         # refuses (false matches, left out of the tables too); sigma at least {mm} mm / {deg} deg.\n\
         # U (Tables 1 and 2), per bin: the share of its estimates whose error is beyond {k} sigma of\n\
         # the model on any axis, as (outliers + 1) / (estimates + 2), at least {floor}; kept in the\n\
         # tables' order (more corners, longer overlap, more features: no larger U) by pooling\n\
         # neighbouring bins. A bin of fewer than {min} estimates keeps the configuration's value.\n\
         #\n\
         # Load it as it is (dsloc check-config / dsloc run --config FILE: every key not set takes\n\
         # its default) or copy the sections below [sim] into a configuration.\n\n\
         # The world the models were fitted in, so that the file loads from any folder.\n\
         [sim]\nworld = {world}\n",
        mm = r.floors.mm,
        deg = r.floors.deg,
        k = r.k_sigma,
        floor = r.u_floor,
        min = r.min_bin_samples,
    );
    for (name, key, fit) in [("TrICP", "laser", &cal.laser), ("SIFT", "vision", &cal.vision)] {
        let which = if fit.on_rotation.is_some() { "translations " } else { "" };
        s += &format!(
            "\n# {name}: {} of {} nominal moves gave evidence; fitted on the {} {which}of them \
             that pass the fusion's gate.\n[fusion.{key}]\n",
            fit.evidence, fit.moves, fit.fitted
        );
        s += &models_toml(&fit.model);
        if let Some((m, n)) = &fit.on_rotation {
            s += &format!(
                "\n# {name} on rotations: fitted on the {n} rotations that pass the gate.\n\
                 [fusion.{key}_on_rotation]\n"
            );
            s += &models_toml(m);
        }
    }
    let t = &cal.laser_table;
    s += "\n# U_icp (Table 1), over TrICP's estimates in every condition (profile cuts too).\n\
          [laser.uncertainty]\n";
    for bin in &cal.laser_bins {
        s += &bin_line(bin);
    }
    s += &format!(
        "# Kept: the overlap length scale L, mm, and U without evidence.\n\
         overlap_scale_mm = {:.1}\nno_evidence = {:.3}\n",
        t.overlap_scale_mm, t.no_evidence
    );
    let v = &cal.vision_table;
    s += "\n# U_sift (Table 2), over SIFT's estimates in every condition (thinned texture too), by\n\
          # the matched features; the bands' edges are kept.\n[vision.uncertainty]\n";
    let (bands, above) = cal.vision_bins.split_at(v.bands.len());
    for bin in bands {
        s += &comment(&bin_comment(bin));
    }
    let rows: Vec<String> = v
        .bands
        .iter()
        .map(|b| {
            format!("{{ max_features = {}, uncertainty = {:.3} }}", b.max_features, b.uncertainty)
        })
        .collect();
    s += &format!("bands = [{}]\n", rows.join(", "));
    for bin in above {
        s += &bin_line(bin);
    }
    s += &format!("# Kept: U without an estimate.\nno_evidence = {:.3}\n", v.no_evidence);
    s
}

/// The three axes' lines of a `[fusion.*]` table.
fn models_toml(m: &SensorModel) -> String {
    let axes = [
        ("Tz", "mm", "tz_mm", m.tz_mm),
        ("Ty", "mm", "ty_mm", m.ty_mm),
        ("theta", "degrees", "theta_deg", m.theta_deg),
    ];
    axes.iter()
        .map(|(axis, unit, key, model)| {
            format!("# {axis} error, {unit}.\n{key} = {}\n", model_toml(model))
        })
        .collect()
}

fn model_toml(m: &ErrorModel) -> String {
    format!("{{ mean = {:.4}, sigma = {:.4} }}", m.mean, m.sigma)
}

/// `text` as comment lines of at most 96 characters.
fn comment(text: &str) -> String {
    let mut out = String::new();
    let mut line = String::from("#");
    for word in text.split_whitespace() {
        if line.chars().count() + 1 + word.chars().count() > 96 && line != "#" {
            out += &line;
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    out + &line + "\n"
}

fn bin_comment(bin: &Bin) -> String {
    let how = match bin.fitted {
        None if (bin.current - bin.value).abs() > 5e-4 => format!(
            "too few to fit: the configuration's {:.3}, clamped to keep the order",
            bin.current
        ),
        None => "too few to fit: the configuration's value".to_string(),
        Some(f) if (f - bin.value).abs() > 5e-4 => {
            format!("fitted {f:.3}, pooled to keep the order; was {:.3}", bin.current)
        }
        Some(_) => format!("was {:.3}", bin.current),
    };
    let what = if bin.key == "half_overlap_factor" { " (f in U = (L - x)/L * f)" } else { "" };
    format!("{}{what}: {} estimates, {} outliers; {how}.", bin.name, bin.samples, bin.outliers)
}

fn bin_line(bin: &Bin) -> String {
    format!("{}{} = {:.3}\n", comment(&bin_comment(bin)), bin.key, bin.value)
}

/// The summary: each sensor's model, then each U bin with its counts.
pub fn summary(cal: &Calibration) -> String {
    let mut models = Table::new(&[
        "sensor",
        "moves",
        "with evidence",
        "fitted on",
        "Tz mm (bias ± σ)",
        "Ty mm (bias ± σ)",
        "θ ° (bias ± σ)",
    ]);
    let pm = |m: ErrorModel, d: usize| format!("{:.d$} ± {:.d$}", m.mean, m.sigma);
    let row = |name: String, f: &ModelFit, m: &SensorModel, fitted: usize| {
        vec![
            name,
            f.moves.to_string(),
            f.evidence.to_string(),
            fitted.to_string(),
            pm(m.tz_mm, 3),
            pm(m.ty_mm, 3),
            pm(m.theta_deg, 4),
        ]
    };
    for (name, f) in [("TrICP", &cal.laser), ("SIFT", &cal.vision)] {
        match &f.on_rotation {
            None => models.push(row(name.to_string(), f, &f.model, f.fitted)),
            Some((m, n)) => {
                models.push(row(format!("{name}, translations"), f, &f.model, f.fitted));
                models.push(row(format!("{name}, rotations"), f, m, *n));
            }
        }
    }
    let bins = |bins: &[Bin]| {
        let mut t = Table::new(&["bin", "key", "estimates", "outliers", "fitted", "was", "U"]);
        for b in bins {
            t.push(vec![
                b.name.clone(),
                b.key.clone(),
                b.samples.to_string(),
                b.outliers.to_string(),
                b.fitted.map_or("kept".into(), |f| format!("{f:.3}")),
                format!("{:.3}", b.current),
                format!("{:.3}", b.value),
            ]);
        }
        t.text()
    };
    format!(
        "error models (estimate − truth), nominal condition:\n{}\n\
         U_icp (Table 1; outliers beyond {k} σ on any axis; half_overlap_factor is f in \
         U = (L − x)/L · f):\n{}\n\
         U_sift (Table 2):\n{}",
        models.text(),
        bins(&cal.laser_bins),
        bins(&cal.vision_bins),
        k = cal.rule.k_sigma,
    )
}

/// The UTC date of a Unix time, `YYYY-MM-DD` (Howard Hinnant's civil-from-days).
pub fn date_of_unix_seconds(secs: u64) -> String {
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(date_of_unix_seconds(0), "1970-01-01");
        assert_eq!(date_of_unix_seconds(951_782_400), "2000-02-29");
        assert_eq!(date_of_unix_seconds(1_798_675_200), "2026-12-31");
    }
}
