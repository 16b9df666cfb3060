//! The default run's estimated cells (issue 15 item 3): a bitonic sort of
//! the paper's 16.7M keys takes 25-47 s a frame on lavapipe, most of an
//! hour's run, so without `--full` a bitonic cell above [`ESTIMATE_KEYS`]
//! keys is measured at a smaller frame of the same aspect and samples
//! (at most that many AO rays) and its sort time scaled to the run's keys
//! by the bitonic network's `n log2(n)^2` compare-exchanges. Everything
//! but the sort is the radix cell's of the same order, measured at full
//! size: both sorts give the same permutation, hence the same trace.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::results::CellResult;
use super::stats::Samples;

/// Above this many AO rays a frame, the default run estimates its bitonic cells.
pub(super) const ESTIMATE_KEYS: u64 = 1 << 20;

/// How an estimated cell was obtained (results.json's `estimate`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct CellEstimate {
    /// The frame the bitonic sort was measured at.
    pub(super) measured_width: u32,
    pub(super) measured_height: u32,
    /// AO rays (sort keys) of that frame, and of the run's frame.
    pub(super) measured_keys: u64,
    pub(super) keys: u64,
    /// The median bitonic sort time measured (ms, every sort pass).
    pub(super) measured_sort_ms: f64,
    /// `keys log2(keys)^2 / (measured_keys log2(measured_keys)^2)`.
    pub(super) scale: f64,
    /// The model, in words.
    pub(super) model: String,
    /// The cell the rest of the frame's times come from.
    pub(super) rest_from: String,
}

/// The smaller frame a cell of `width x height` at `spp` is measured at to
/// be estimated: the same aspect, at most [`ESTIMATE_KEYS`] AO rays;
/// `None` when the frame has no more than that.
pub(super) fn reduced_size(width: u32, height: u32, spp: u32) -> Option<(u32, u32)> {
    let rays = u64::from(width) * u64::from(height) * u64::from(spp.max(1));
    if rays <= ESTIMATE_KEYS {
        return None;
    }
    let f = (ESTIMATE_KEYS as f64 / rays as f64).sqrt();
    let side = |s: u32| ((f64::from(s) * f).floor() as u32).max(1);
    Some((side(width), side(height)))
}

/// `n log2(n)^2`, the bitonic network's compare-exchanges up to a constant.
fn bitonic_cost(n: u64) -> f64 {
    let n = n.max(2) as f64;
    n * n.log2().powi(2)
}

/// Whether a pass is a sort pass of `algorithm` (`sort_radix`,
/// `csd_sort_bitonic`, `csd_sort_bitonic_pad`, ...).
fn is_sort_pass(name: &str, algorithm: &str) -> bool {
    name.contains(&format!("sort_{algorithm}"))
}

fn sort_ms(cell: &CellResult, algorithm: &str) -> f64 {
    cell.pass_median_ms.iter().filter(|(n, _)| is_sort_pass(n, algorithm)).map(|(_, ms)| ms).sum()
}

/// The bitonic cell at the run's size from `small` (the bitonic cell
/// measured at `measured`'s frame) and `radix` (the same order and layout
/// with radix sort, measured at the run's size).
pub(super) fn estimate(small: &CellResult, radix: &CellResult, measured: (u32, u32)) -> CellResult {
    let measured_sort_ms = sort_ms(small, "bitonic");
    let scale = bitonic_cost(radix.ao_rays) / bitonic_cost(small.ao_rays);
    let sort = measured_sort_ms * scale;
    let reorder = radix.reorder_ms.median - sort_ms(radix, "radix") + sort;
    let total = radix.total_ms.median - radix.reorder_ms.median + reorder;
    let mut pass_median_ms: BTreeMap<String, f64> = radix
        .pass_median_ms
        .iter()
        .filter(|(n, _)| !is_sort_pass(n, "radix"))
        .map(|(n, ms)| (n.clone(), *ms))
        .collect();
    for (name, ms) in small.pass_median_ms.iter().filter(|(n, _)| is_sort_pass(n, "bitonic")) {
        pass_median_ms.insert(name.clone(), ms * scale);
    }
    CellResult {
        sort: small.sort.clone(),
        reorder_ms: Samples::new(vec![reorder]),
        total_ms: Samples::new(vec![total]),
        pass_median_ms,
        estimate: Some(CellEstimate {
            measured_width: measured.0,
            measured_height: measured.1,
            measured_keys: small.ao_rays,
            keys: radix.ao_rays,
            measured_sort_ms,
            scale,
            model: "bitonic sort time scales as n log2(n)^2 (compare-exchanges of the network); \
                    the rest of the frame is the radix cell's (the same permutation)"
                .into(),
            rest_from: format!("{} ({}, {})", radix.order, radix.sort, radix.bvh),
        }),
        ..radix.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(sort: &str, rays: u64, passes: &[(&str, f64)], reorder: f64, total: f64) -> CellResult {
        let s = |v: f64| Samples::new(vec![v]);
        CellResult {
            order: "hash32".into(),
            sort: sort.into(),
            bvh: "cwbvh".into(),
            bvh_nodes: 1,
            bvh_bytes: 1,
            bvh_build_ms: 1.0,
            render_ms: s(10.0),
            trace_ms: s(8.0),
            shade_ms: s(2.0),
            reorder_ms: s(reorder),
            total_ms: s(total),
            pass_median_ms: passes.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
            ao_rays: rays,
            hit_pixels: rays / 4,
            mrays_per_s: 1.0,
            ao_checksum: "c".into(),
            estimate: None,
        }
    }

    #[test]
    fn the_sort_scales_by_n_log2_n_squared_and_the_rest_is_the_radix_cells() {
        // 2^20 keys measured, 2^24 estimated: 16 * (24/20)^2 = 23.04.
        let small = cell("bitonic", 1 << 20, &[("sort_bitonic", 100.0), ("gather", 1.0)], 105.0, 120.0);
        let radix = cell("radix", 1 << 24, &[("sort_radix", 30.0), ("gather", 5.0), ("any_hit", 8.0)], 40.0, 60.0);
        let e = estimate(&small, &radix, (256, 256));
        let est = e.estimate.as_ref().unwrap();
        assert!((est.scale - 23.04).abs() < 1e-9, "{}", est.scale);
        assert!((e.pass_median_ms["sort_bitonic"] - 2304.0).abs() < 1e-6);
        assert!(!e.pass_median_ms.contains_key("sort_radix"));
        assert_eq!(e.pass_median_ms["gather"], 5.0, "the radix cell's other passes");
        assert!((e.reorder_ms.median - (40.0 - 30.0 + 2304.0)).abs() < 1e-6);
        assert!((e.total_ms.median - (60.0 - 40.0 + e.reorder_ms.median)).abs() < 1e-6);
        assert_eq!((e.sort.as_str(), e.render_ms.median, e.ao_rays), ("bitonic", 10.0, 1 << 24));
    }

    #[test]
    fn frames_above_the_limit_shrink_to_it_in_their_aspect() {
        assert_eq!(reduced_size(1024, 1024, 16), Some((256, 256)));
        assert_eq!(reduced_size(2048, 1024, 16), Some((362, 181)));
        assert_eq!(reduced_size(256, 256, 16), None);
        assert_eq!(reduced_size(128, 128, 4), None);
    }
}
