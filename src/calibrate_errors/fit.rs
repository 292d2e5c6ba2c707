//! The fit itself, pure over the samples (module docs of `calibrate_errors`: the rule).

use super::{CalibrateError, Samples};
use crate::experiment::stats::{fit_sensor_model, SigmaFloors};
use crate::fusion::{MoveKind, SensorModel};
use crate::laser::uncertainty::UncertaintyTable;
use crate::vision::uncertainty::{SiftBand, SiftUncertaintyTable};

/// The constants of the rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    /// An error beyond this many σ of the model, on any axis, is an outlier.
    pub k_sigma: f64,
    /// A bin with fewer samples keeps the configuration's value.
    pub min_bin_samples: usize,
    /// No fitted U is below this.
    pub u_floor: f64,
    /// Floors on the fitted σ.
    pub floors: SigmaFloors,
}

impl Default for Rule {
    fn default() -> Self {
        Rule { k_sigma: 3.0, min_bin_samples: 10, u_floor: 0.05, floors: SigmaFloors::default() }
    }
}

/// A sensor's fitted error model and what it is fitted on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelFit {
    /// On every move, or on translations when `on_rotation` is set.
    pub model: SensorModel,
    /// On rotations, when there were enough of each kind: (model, samples fitted on).
    pub on_rotation: Option<(SensorModel, usize)>,
    /// Nominal moves the sensor was run on, those that gave evidence, and those of them the
    /// model is fitted on (the others the fusion's gate refuses: false matches).
    pub moves: usize,
    pub evidence: usize,
    pub fitted: usize,
}

/// One bin of a U table.
#[derive(Debug, Clone, PartialEq)]
pub struct Bin {
    /// What the bin holds, e.g. `1 corner`, `≤ 7 features`.
    pub name: String,
    /// The key of the table it sets, e.g. `one_corner`, `bands[1]`.
    pub key: String,
    pub samples: usize,
    pub outliers: usize,
    /// The value the bin's data give before the shape is enforced; `None`: kept (too few).
    pub fitted: Option<f64>,
    /// The configuration's value, and the one written.
    pub current: f64,
    pub value: f64,
}

impl ModelFit {
    /// The model for a move of `kind`.
    pub fn model_for(&self, kind: MoveKind) -> &SensorModel {
        match (&self.on_rotation, kind) {
            (Some((m, _)), MoveKind::Rotation) => m,
            _ => &self.model,
        }
    }
}

impl Bin {
    pub fn kept(&self) -> bool {
        self.fitted.is_none()
    }
}

/// Everything fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub laser: ModelFit,
    pub vision: ModelFit,
    pub laser_table: UncertaintyTable,
    pub laser_bins: Vec<Bin>,
    pub vision_table: SiftUncertaintyTable,
    pub vision_bins: Vec<Bin>,
    pub rule: Rule,
}

/// Fit the error models on the nominal samples, then the U tables on every sample; the
/// current tables give the bins' edges and the values of the bins without enough data.
pub fn calibrate(
    samples: &Samples,
    laser_table: &UncertaintyTable,
    vision_table: &SiftUncertaintyTable,
    rule: &Rule,
) -> Result<Calibration, CalibrateError> {
    let nominal_laser =
        samples.laser.iter().filter(|s| s.nominal).map(|s| (s.error, s.gated, s.kind));
    let laser = model_fit("TrICP", samples.laser_moves, nominal_laser.collect(), rule)?;
    let nominal_vision =
        samples.vision.iter().filter(|s| s.nominal).map(|s| (s.error, s.gated, s.kind));
    let vision = model_fit("SIFT", samples.vision_moves, nominal_vision.collect(), rule)?;

    let l = laser_table.overlap_scale_mm;
    let laser_bin = |corners: usize, x: f64| match corners {
        0 => 0,
        1 => 1,
        _ if x.max(0.0) <= l / 2.0 => 2,
        _ => 3,
    };
    let mut counts = [Count::default(); 4];
    // Σ (L − x)/L over the x ≤ L/2 bin: the table's U there is that weight times f.
    let mut weight = 0.0;
    for s in samples.laser.iter().filter(|s| !s.gated) {
        let b = laser_bin(s.corners, s.overlap_mm);
        counts[b].add(outlier(laser.model_for(s.kind), &s.error, rule.k_sigma));
        if b == 2 {
            weight += (l - s.overlap_mm.max(0.0)) / l;
        }
    }
    let rates: Vec<Option<f64>> = counts.iter().map(|c| c.rate(rule)).collect();
    let mean_weight = weight / counts[2].samples.max(1) as f64;
    // The chain no_corner ≥ one_corner ≥ f ≥ 2 · well_overlapped.
    let fitted = [rates[0], rates[1], rates[2].map(|r| r / mean_weight), rates[3].map(|r| 2.0 * r)];
    let t = laser_table;
    let current = [t.no_corner, t.one_corner, t.half_overlap_factor, 2.0 * t.well_overlapped];
    let chain = non_increasing(&current, &fitted, &counts);
    let unit = |v: f64| v.clamp(0.0, 1.0);
    let laser_table = UncertaintyTable {
        no_corner: unit(chain[0]),
        one_corner: unit(chain[1]),
        half_overlap_factor: unit(chain[2]),
        well_overlapped: unit(chain[3] / 2.0),
        ..t.clone()
    };
    let names = [
        ("0 corners".to_string(), "no_corner"),
        ("1 corner".to_string(), "one_corner"),
        (format!("≥ 2 corners, x ≤ {:.0} mm", l / 2.0), "half_overlap_factor"),
        (format!("≥ 2 corners, x > {:.0} mm", l / 2.0), "well_overlapped"),
    ];
    let written = [
        laser_table.no_corner,
        laser_table.one_corner,
        laser_table.half_overlap_factor,
        laser_table.well_overlapped,
    ];
    let halve = |k: usize, v: f64| if k == 3 { v / 2.0 } else { v };
    let laser_bins = (0..4)
        .map(|k| Bin {
            name: names[k].0.clone(),
            key: names[k].1.to_string(),
            samples: counts[k].samples,
            outliers: counts[k].outliers,
            fitted: fitted[k].map(|v| halve(k, v)),
            current: halve(k, current[k]),
            value: written[k],
        })
        .collect();

    let (vision_table, vision_bins) = sift_table(samples, &vision, vision_table, rule);
    Ok(Calibration {
        laser,
        vision,
        laser_table,
        laser_bins,
        vision_table,
        vision_bins,
        rule: *rule,
    })
}

/// Table 2 with the current bands' edges, each band's U (and `above`) fitted.
fn sift_table(
    samples: &Samples,
    model: &ModelFit,
    table: &SiftUncertaintyTable,
    rule: &Rule,
) -> (SiftUncertaintyTable, Vec<Bin>) {
    let n = table.bands.len();
    let mut counts = vec![Count::default(); n + 1];
    for s in samples.vision.iter().filter(|s| !s.gated) {
        let b = table.bands.iter().position(|b| s.inliers <= b.max_features as usize);
        counts[b.unwrap_or(n)].add(outlier(model.model_for(s.kind), &s.error, rule.k_sigma));
    }
    let fitted: Vec<Option<f64>> = counts.iter().map(|c| c.rate(rule)).collect();
    let current: Vec<f64> =
        table.bands.iter().map(|b| b.uncertainty).chain([table.above]).collect();
    let chain = non_increasing(&current, &fitted, &counts);
    let out = SiftUncertaintyTable {
        bands: table
            .bands
            .iter()
            .zip(&chain)
            .map(|(b, &u)| SiftBand {
                max_features: b.max_features,
                uncertainty: u.clamp(0.0, 1.0),
            })
            .collect(),
        above: chain.get(n).copied().unwrap_or(table.above).clamp(0.0, 1.0),
        no_evidence: table.no_evidence,
    };
    let bins = (0..=n)
        .map(|k| {
            let (name, key) = match table.bands.get(k) {
                Some(b) => (format!("≤ {} features", b.max_features), format!("bands[{k}]")),
                None => {
                    let last = table.bands.last().map_or(0, |b| b.max_features);
                    (format!("> {last} features"), "above".to_string())
                }
            };
            Bin {
                name,
                key,
                samples: counts[k].samples,
                outliers: counts[k].outliers,
                fitted: fitted[k],
                current: current[k],
                value: out.bands.get(k).map_or(out.above, |b| b.uncertainty),
            }
        })
        .collect();
    (out, bins)
}

/// The model of the nominal errors that pass the gate (`(error, gated, kind)`): one for each
/// kind of move when both have `rule.min_bin_samples`, else one for all.
fn model_fit(
    sensor: &'static str,
    moves: usize,
    errors: Vec<([f64; 3], bool, MoveKind)>,
    rule: &Rule,
) -> Result<ModelFit, CalibrateError> {
    let evidence = errors.len();
    let kept: Vec<([f64; 3], MoveKind)> =
        errors.into_iter().filter(|e| !e.1).map(|e| (e.0, e.2)).collect();
    let of_kind = |kind: MoveKind| -> Vec<[f64; 3]> {
        kept.iter().filter(|e| e.1 == kind).map(|e| e.0).collect()
    };
    let (straight, turns) = (of_kind(MoveKind::Translation), of_kind(MoveKind::Rotation));
    let fit = |errors: &[[f64; 3]]| fit_sensor_model(errors, rule.floors);
    let enough = rule.min_bin_samples.max(2);
    if straight.len() >= enough && turns.len() >= enough {
        if let (Some(model), Some(on_rotation)) = (fit(&straight), fit(&turns)) {
            let on_rotation = Some((on_rotation, turns.len()));
            return Ok(ModelFit { model, on_rotation, moves, evidence, fitted: straight.len() });
        }
    }
    let all: Vec<[f64; 3]> = kept.iter().map(|e| e.0).collect();
    let model =
        fit(&all).ok_or(CalibrateError::TooFewEvidence { sensor, moves, evidence: all.len() })?;
    Ok(ModelFit { model, on_rotation: None, moves, evidence, fitted: all.len() })
}

/// Whether `error` lies beyond `k` σ of `model` on any axis (a non-finite error does).
pub fn outlier(model: &SensorModel, error: &[f64; 3], k: f64) -> bool {
    let axes = [model.tz_mm, model.ty_mm, model.theta_deg];
    let within = |m: &crate::fusion::ErrorModel, e: f64| (e - m.mean).abs() <= k * m.sigma;
    axes.iter().zip(error).any(|(m, e)| !e.is_finite() || !within(m, *e))
}

/// Samples and outliers of one bin.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Count {
    samples: usize,
    outliers: usize,
}

impl Count {
    fn add(&mut self, outlier: bool) {
        self.samples += 1;
        self.outliers += usize::from(outlier);
    }

    /// The bin's U by the rule; `None` with too few samples.
    fn rate(&self, rule: &Rule) -> Option<f64> {
        (self.samples >= rule.min_bin_samples.max(1)).then(|| {
            let laplace = (self.outliers as f64 + 1.0) / (self.samples as f64 + 2.0);
            laplace.max(rule.u_floor)
        })
    }
}

/// The chain made non-increasing: the fitted entries by weighted pool-adjacent-violators
/// (weights: samples), each kept entry (`fitted` None) its `current` value clamped between
/// the entries before and the fitted one after it.
fn non_increasing(current: &[f64], fitted: &[Option<f64>], counts: &[Count]) -> Vec<f64> {
    // Blocks of pooled entries: (Σ w·v, Σ w, members).
    let mut blocks: Vec<(f64, f64, Vec<usize>)> = Vec::new();
    for (i, v) in fitted.iter().enumerate() {
        let Some(v) = *v else { continue };
        let w = counts.get(i).map_or(1.0, |c| c.samples.max(1) as f64);
        blocks.push((v * w, w, vec![i]));
        while let [.., a, b] = blocks.as_slice() {
            if a.0 / a.1 >= b.0 / b.1 {
                break;
            }
            let Some(last) = blocks.pop() else { break };
            if let Some(prev) = blocks.last_mut() {
                prev.0 += last.0;
                prev.1 += last.1;
                prev.2.extend(last.2);
            }
        }
    }
    let mut out = current.to_vec();
    for (sum, w, members) in &blocks {
        for &i in members {
            out[i] = sum / w;
        }
    }
    for i in 0..out.len() {
        if fitted.get(i).is_some_and(Option::is_some) {
            continue;
        }
        let upper = if i == 0 { f64::INFINITY } else { out[i - 1] };
        let next_fitted = (i + 1..out.len()).find(|&j| fitted.get(j).is_some_and(Option::is_some));
        let lower = next_fitted.map_or(f64::NEG_INFINITY, |j| out[j]);
        out[i] = out[i].min(upper).max(lower);
    }
    out
}

#[cfg(test)]
mod tests;
