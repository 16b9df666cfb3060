//! The statistics of `rayorder bench`: medians of timed runs, and the
//! times a frame report is read for (passes by name, render and shade
//! time). The lowest of the bench modules: it uses none of them.

use rayorder_core::report::FrameReport;
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;

/// Median and every sample of one quantity, in milliseconds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct Samples {
    /// The median of `samples`.
    #[serde(deserialize_with = "f64_or_nan")]
    pub(super) median: f64,
    /// Every timed run.
    #[serde(deserialize_with = "vec_f64_or_nan")]
    pub(super) samples: Vec<f64>,
}

/// Reads a number that results.json may hold as `null`: serde_json writes
/// a NaN (a median of nothing) as `null`, and `--resume` must read back
/// what the run wrote.
pub(super) fn f64_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// [`f64_or_nan`] for every number of a list.
fn vec_f64_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

impl Samples {
    pub(super) fn new(samples: Vec<f64>) -> Samples {
        Samples { median: median(&samples), samples }
    }

    /// One quantity `f` of every report.
    pub(super) fn of(reports: &[FrameReport], f: impl Fn(&FrameReport) -> f64) -> Samples {
        Samples::new(reports.iter().map(f).collect())
    }
}

pub(super) fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

pub(super) fn pass_ms(report: &FrameReport, name: &str) -> f64 {
    report.passes.iter().filter(|p| p.name == name).map(|p| p.ms).sum()
}

/// The render time of a frame (see `CellResult::render_ms`).
pub(super) fn render_ms(report: &FrameReport) -> f64 {
    report.trace_ms + shade_ms(report)
}

pub(super) fn shade_ms(report: &FrameReport) -> f64 {
    pass_ms(report, "shade") + pass_ms(report, "ao_accumulate")
}

/// Median of every pass the frames ran, by name.
pub(super) fn pass_medians(reports: &[FrameReport]) -> BTreeMap<String, f64> {
    let mut names: Vec<String> = Vec::new();
    for r in reports {
        for p in &r.passes {
            if !names.contains(&p.name) {
                names.push(p.name.clone());
            }
        }
    }
    names
        .into_iter()
        .map(|n| {
            let m = median(&reports.iter().map(|r| pass_ms(r, &n)).collect::<Vec<_>>());
            (n, m)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(super::median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(super::median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
