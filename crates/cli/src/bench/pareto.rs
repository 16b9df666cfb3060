//! Reorder cost against trace gain (issue 13): every row of a scene's key
//! study (the static orders, every key with `hash32`, `hash192`,
//! `tile-sort`) as a point, its Pareto front (no other row both costs less
//! to reorder and gains more in the trace), as a labelled scatter chart
//! and a Markdown table.

use super::results::{BenchResults, SceneResult};
use super::studies::static_1d_row;
use crate::charts::{self, LabelledPoint, Scatter};
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

/// One row of the key study as a point of the Pareto chart.
pub(super) struct ParetoPoint {
    /// `key K` or the order's name.
    pub(super) label: String,
    /// The order the row ran.
    pub(super) order: String,
    /// Median reorder time (ms).
    pub(super) reorder_ms: f64,
    /// `static-1d`'s median trace time over this row's.
    pub(super) trace_gain: f64,
    /// `static-1d`'s trace over this row's reorder + trace.
    pub(super) net_gain: f64,
    /// On the Pareto front of (less reorder, more trace gain).
    pub(super) front: bool,
}

/// The points of a scene's key study, in its row order; empty without a
/// `static-1d` row.
pub(super) fn points(sc: &SceneResult) -> Vec<ParetoPoint> {
    let Some(base) = static_1d_row(&sc.keys) else { return Vec::new() };
    let base_trace = base.trace_ms.median;
    let mut pts: Vec<ParetoPoint> = sc
        .keys
        .iter()
        .map(|k| ParetoPoint {
            label: k.label(),
            order: k.order.clone(),
            reorder_ms: k.reorder_ms.median,
            trace_gain: base_trace / k.trace_ms.median,
            net_gain: base_trace / (k.reorder_ms.median + k.trace_ms.median),
            front: false,
        })
        .collect();
    let dominated = |i: usize| {
        let p = &pts[i];
        pts.iter().enumerate().any(|(j, q)| {
            j != i
                && q.reorder_ms <= p.reorder_ms
                && q.trace_gain >= p.trace_gain
                && (q.reorder_ms < p.reorder_ms || q.trace_gain > p.trace_gain)
        })
    };
    let front: Vec<bool> = (0..pts.len()).map(|i| pts[i].trace_gain.is_finite() && !dominated(i)).collect();
    for (p, f) in pts.iter_mut().zip(front) {
        p.front = f;
    }
    pts
}

/// The Pareto tables as Markdown, one per scene with a key study.
pub(super) fn pareto_md(bench: &BenchResults) -> String {
    let mut s = String::new();
    for sc in &bench.scenes {
        let pts = points(sc);
        if pts.is_empty() {
            continue;
        }
        let _ = writeln!(
            s,
            "**Reorder cost against trace gain, {}** (the key study's rows; gains against `static-1d`'s trace; \
             front: no other row reorders for less and traces faster)\n",
            sc.label
        );
        let _ = writeln!(s, "| key / order | order | reorder | trace gain | net gain | Pareto front |");
        let _ = writeln!(s, "|---|---|---:|---:|---:|:---:|");
        let mut order: Vec<&ParetoPoint> = pts.iter().collect();
        order.sort_by(|a, b| a.reorder_ms.total_cmp(&b.reorder_ms));
        for p in order {
            let _ = writeln!(
                s,
                "| {} | {} | {:.1} ms | {:.3}x | {:.3}x | {} |",
                p.label,
                p.order,
                p.reorder_ms,
                p.trace_gain,
                p.net_gain,
                if p.front { "yes" } else { "" }
            );
        }
        s.push('\n');
    }
    s
}

/// Writes `keys_pareto.png` (one series per scene); returns whether it
/// had points to draw.
pub(super) fn write_chart(bench: &BenchResults, out: &Path, size: &str) -> Result<bool> {
    let series: Vec<(String, Vec<LabelledPoint>)> = bench
        .scenes
        .iter()
        .map(|sc| {
            let pts = points(sc).into_iter().map(|p| (p.reorder_ms, p.trace_gain, p.label)).collect::<Vec<_>>();
            (sc.label.clone(), pts)
        })
        .filter(|(_, p)| !p.is_empty())
        .collect();
    if series.is_empty() {
        return Ok(false);
    }
    let title = format!("Reorder cost against trace gain, every key and order ({size})");
    charts::scatter(
        &out.join("keys_pareto.png"),
        &Scatter {
            title: &title,
            x_desc: "reorder ms (keys + sort + gather)",
            y_desc: "trace gain vs static-1d",
            reference_y: Some(1.0),
            series,
        },
    )?;
    Ok(true)
}
