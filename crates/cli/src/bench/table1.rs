//! Table 1 of `rayorder bench`: every cell (order, sort and BVH layout)
//! of a scene rendered one warm-up and `K` timed frames, summarized to
//! medians, and the table itself as Markdown (with the speedups against
//! `static-1d`), the trace speed per order and layout, and the CSV.

use anyhow::{bail, Context, Result};
use indicatif::ProgressBar;
use rayorder_core::camera::Camera;
use rayorder_core::report::FrameReport;
use rayorder_core::settings::{BvhLayout, FrameSettings, Order, SortAlgorithm};
use rayorder_render::Frame;
use std::fmt::Write as _;

use super::backends::Backends;
use super::format::{csv_field, fmt_ms};
use super::results::{cell, layout_cell, AutoPaired, BenchResults, CellResult, SceneResult};
use super::stats::{pass_medians, render_ms, shade_ms, Samples};

/// One benchmarked configuration: an order, for the dynamic orders a
/// sort, and the BVH layout both trace passes traverse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct CellKey {
    order: Order,
    /// `None` for the static orders, which sort nothing, and `tile-sort`
    /// and `coherent-gen`, which have their own sort.
    sort: Option<SortAlgorithm>,
    bvh: BvhLayout,
}

impl CellKey {
    /// Table 1's cells (every order and sort) in the first of `layouts`,
    /// then one cell per order (radix sort) in each other layout: the
    /// trace table's rows (the sort does not change what is traced).
    pub(super) fn all(layouts: &[BvhLayout]) -> Vec<CellKey> {
        let mut cells = Vec::new();
        for (i, &bvh) in layouts.iter().enumerate() {
            for order in Order::ALL {
                if !order.uses_sort_setting() {
                    cells.push(CellKey { order, sort: None, bvh });
                } else if i == 0 {
                    for sort in [SortAlgorithm::Radix, SortAlgorithm::Bitonic] {
                        cells.push(CellKey { order, sort: Some(sort), bvh });
                    }
                } else {
                    cells.push(CellKey { order, sort: Some(SortAlgorithm::Radix), bvh });
                }
            }
        }
        cells
    }

    /// `order (sort, bvh)`, as the progress bar and messages name a cell.
    pub(super) fn describe(self) -> String {
        format!("{} ({}, {})", self.order, self.sort_name(), self.bvh)
    }

    /// Whether the cell sorts with the bitonic network.
    pub(super) fn is_bitonic(self) -> bool {
        self.sort == Some(SortAlgorithm::Bitonic)
    }

    /// The same order and layout with radix sort.
    pub(super) fn with_radix(self) -> CellKey {
        CellKey { sort: Some(SortAlgorithm::Radix), ..self }
    }

    /// Whether `result` is this cell's.
    pub(super) fn matches(self, result: &CellResult) -> bool {
        result.order == self.order.name() && result.sort == self.sort_name() && result.bvh == self.bvh.name()
    }

    /// The order and sort, without the layout: steps of one kind cost
    /// alike (the progress estimate's kinds).
    pub(super) fn kind(self) -> String {
        format!("{}/{}", self.order, self.sort_name())
    }

    pub(super) fn sort_name(self) -> &'static str {
        match (self.order, self.sort) {
            // Its own counting sort in work-group memory (extension E8).
            (order, _) if order.is_tiled() => "tile",
            (_, sort) => sort.map_or("none", SortAlgorithm::name),
        }
    }
}

/// Renders one cell of a scene, one warm-up and `runs` timed frames, and
/// checks that every timed frame gives the AO image of `reference` (the
/// checksum and what gave it; the first frame's when `None`). The warm-up
/// renders at `warm_up` pixels where given (a smaller frame: it compiles
/// the order's pipelines and builds the layout, neither of which depends
/// on the size), else at the cell's size, when it is checked too. Returns
/// the cell's result and its first frame at the cell's size (the scene's
/// images).
#[allow(clippy::too_many_arguments)]
pub(super) fn run_cell(
    renderer: &Backends<'_>,
    camera: &Camera,
    base_settings: &FrameSettings,
    cell: CellKey,
    runs: u32,
    warm_up: Option<(u32, u32)>,
    spec: &str,
    reference: &mut Option<(String, String)>,
    bar: &ProgressBar,
) -> Result<(CellResult, Frame)> {
    let mut first_frame: Option<Frame> = None;
    let settings = FrameSettings {
        order: cell.order,
        sort: cell.sort.unwrap_or(SortAlgorithm::Radix),
        bvh: cell.bvh,
        ..*base_settings
    };
    let describe =
        || format!("rendering {spec} with order {}, sort {} and bvh {}", cell.order, cell.sort_name(), cell.bvh);
    let mut reports = Vec::new();
    // Run 0 is the warm-up: the first frame of a layout the renderer
    // has not used builds it (outside the frame's timings), and the
    // first dispatch of each pipeline compiles it.
    let mut first_run = 0;
    if let Some((width, height)) = warm_up {
        renderer.render(camera, &FrameSettings { width, height, ..settings }).with_context(describe)?;
        bar.inc(1);
        first_run = 1;
    }
    for run in first_run..=runs {
        let frame = renderer.render(camera, &settings).with_context(describe)?;
        bar.inc(1);
        let checksum = frame.report.ao_checksum.clone();
        let what = format!("{}, run {run}", cell.describe());
        match reference {
            None => *reference = Some((checksum, what)),
            Some((want, first)) if *want != checksum => {
                bail!("{spec}: AO checksum {checksum} of {what} differs from {want} of {first}: every order and BVH layout must give the same AO image")
            }
            Some(_) => {}
        }
        if run > 0 {
            reports.push(frame.report.clone());
        }
        if first_frame.is_none() {
            first_frame = Some(frame);
        }
    }
    Ok((summarize(cell, &reports), first_frame.context("no frame rendered")?))
}

/// The medians of a cell's timed runs.
fn summarize(cell: CellKey, reports: &[FrameReport]) -> CellResult {
    summarize_as(cell.order.name(), cell.sort_name(), cell.bvh.name(), reports)
}

/// The medians of timed runs (at least one) as the cell `order` (`sort`,
/// `bvh`): Table 1's cells and its `auto` row.
pub(super) fn summarize_as(order: &str, sort: &str, bvh: &str, reports: &[FrameReport]) -> CellResult {
    let collect = |f: &dyn Fn(&FrameReport) -> f64| Samples::of(reports, f);
    let pass_median_ms = pass_medians(reports);
    let trace = collect(&|r| r.trace_ms);
    let first = &reports[0];
    let mrays_per_s = if trace.median > 0.0 { first.ao_rays as f64 / (trace.median * 1e3) } else { 0.0 };
    CellResult {
        order: order.to_string(),
        sort: sort.to_string(),
        bvh: bvh.to_string(),
        bvh_nodes: first.bvh_nodes,
        bvh_bytes: first.bvh_bytes,
        bvh_build_ms: first.bvh_build_ms,
        render_ms: collect(&render_ms),
        shade_ms: collect(&shade_ms),
        reorder_ms: collect(&|r| r.reorder_ms.total),
        total_ms: collect(&|r| r.total_ms),
        trace_ms: trace,
        pass_median_ms,
        ao_rays: first.ao_rays,
        hit_pixels: first.hit_pixels,
        mrays_per_s,
        ao_checksum: first.ao_checksum.clone(),
        estimate: None,
    }
}

/// A cell's name in Table 1's speed-up rows: the order, with its sort
/// where the order takes one (`hash32 (radix)`).
fn cell_label(order: &str, sort: &str) -> String {
    if sort == "none" || sort == "tile" {
        order.to_string()
    } else {
        format!("{order} ({sort})")
    }
}

fn fmt_speedup(base: f64, other: f64) -> String {
    if other > 0.0 && base.is_finite() && other.is_finite() {
        format!("{:.2}x", base / other)
    } else {
        "n/a".into()
    }
}

/// The paper's Table 1 as Markdown: render times, reorder times, and
/// speedups against `static-1d` (render only, as the paper reports, and
/// reorder + render). Dynamic orders' render times are those of the radix
/// cells (both sorts give the same permutation).
pub(super) fn table1(bench: &BenchResults) -> String {
    let scenes = &bench.scenes;
    let mut s = String::new();
    s.push_str("| |");
    for sc in scenes {
        let _ = write!(s, " {} ({:.2} KTriangles) |", sc.label, sc.triangles as f64 / 1e3);
    }
    s.push_str("\n|---|");
    for _ in scenes {
        s.push_str("---:|");
    }
    s.push('\n');
    let mut row = |label: &str, value: &dyn Fn(&SceneResult) -> String| {
        let _ = write!(s, "| {label} |");
        for sc in scenes {
            let _ = write!(s, " {} |", value(sc));
        }
        s.push('\n');
    };
    let get = |sc: &SceneResult, order: &str, sort: &str, f: fn(&CellResult) -> f64| {
        cell(sc, order, sort).map_or(f64::NAN, f)
    };
    // An estimated cell's numbers say so (issue 15 item 3).
    let estimated =
        |sc: &SceneResult, order: &str, sort: &str| cell(sc, order, sort).is_some_and(|c| c.estimate.is_some());
    let mark = |text: String, estimated: bool| if estimated { format!("{text} (est.)") } else { text };
    let render = |c: &CellResult| c.render_ms.median;
    let reorder = |c: &CellResult| c.reorder_ms.median;
    let both = CellResult::reorder_render_ms;

    row("**render time**", &|_| String::new());
    let renders = [
        ("static-1d", "none", "static 1D (static-1d)"),
        ("static-3d", "none", "static 3D (static-3d)"),
        ("hash32", "radix", "dynamic 32-bit (hash32)"),
        ("hash192", "radix", "dynamic 192-bit (hash192)"),
        ("csd32", "radix", "c.s.d. 32-bit (csd32)"),
        ("tile-sort", "tile", "tile sort (tile-sort, E8)"),
        ("coherent-gen", "tile", "coherent generation (coherent-gen)"),
    ];
    for (order, sort, label) in renders {
        row(label, &|sc| fmt_ms(get(sc, order, sort, render)));
    }
    // The `auto` row (extension E9), where the run measured it.
    let has_auto = scenes.iter().any(|sc| sc.auto.is_some());
    let auto = |sc: &SceneResult, f: fn(&CellResult) -> f64| sc.auto.as_ref().map_or(f64::NAN, |a| f(&a.cell));
    let chose = |sc: &SceneResult, text: String| match &sc.auto {
        Some(a) => format!("{text} ({})", a.chosen),
        None => text,
    };
    if has_auto {
        row("auto (chosen order)", &|sc| chose(sc, fmt_ms(auto(sc, render))));
    }
    row("**reorder time**", &|_| String::new());
    for (order, label) in [("hash192", "sort 192-bit"), ("hash32", "sort 32-bit"), ("csd32", "c.s.d. 32-bit")] {
        for sort in ["bitonic", "radix"] {
            row(&format!("{label}, {sort}"), &|sc| {
                mark(fmt_ms(get(sc, order, sort, reorder)), estimated(sc, order, sort))
            });
        }
    }
    row("tile sort, 4-bit bins", &|sc| fmt_ms(get(sc, "tile-sort", "tile", reorder)));
    row("coherent generation, 4-bit bins", &|sc| fmt_ms(get(sc, "coherent-gen", "tile", reorder)));
    if has_auto {
        row("auto: probe + chosen order's reorder", &|sc| fmt_ms(auto(sc, reorder)));
    }
    row("**speedup vs static-1d, render only**", &|_| String::new());
    for (order, sort, _) in &renders[1..] {
        row(&format!("render: {order}"), &|sc| {
            fmt_speedup(get(sc, "static-1d", "none", render), get(sc, order, sort, render))
        });
    }
    row("**speedup vs static-1d, reorder + render**", &|_| String::new());
    let mut combos = vec![("static-3d", "none")];
    for order in ["hash32", "hash192", "csd32"] {
        combos.push((order, "radix"));
        combos.push((order, "bitonic"));
    }
    combos.push(("tile-sort", "tile"));
    combos.push(("coherent-gen", "tile"));
    for &(order, sort) in &combos {
        row(&format!("reorder + render: {}", cell_label(order, sort)), &|sc| {
            mark(
                fmt_speedup(get(sc, "static-1d", "none", both), get(sc, order, sort, both)),
                estimated(sc, order, sort),
            )
        });
    }
    if has_auto {
        row("**reorder + render: auto**", &|sc| {
            chose(sc, fmt_speedup(get(sc, "static-1d", "none", both), auto(sc, both)))
        });
    }
    fn paired(sc: &SceneResult) -> Option<&AutoPaired> {
        sc.auto.as_ref().and_then(|a| a.paired.as_ref())
    }
    let has_paired = scenes.iter().any(|sc| paired(sc).is_some());
    let has_rounds = scenes.iter().any(|sc| !sc.rounds.is_empty());
    if has_rounds {
        row("**interleaved rounds: speedup vs static-1d, reorder + render**", &|_| String::new());
        for &(order, sort) in &TRACE_ORDERS[1..] {
            row(&format!("rounds: {}", cell_label(order, sort)), &|sc| {
                sc.round(order, sort).map_or_else(String::new, |c| format!("{:.2}x", c.vs_static1d.median))
            });
        }
    }
    if has_paired {
        row("**auto, interleaved rounds: vs best fixed order**", &|sc| {
            paired(sc).map_or_else(String::new, |p| format!("{:.2}x ({})", p.vs_best.median, p.best_order))
        });
        row("**auto, interleaved rounds: vs static-1d**", &|sc| {
            paired(sc).map_or_else(String::new, |p| format!("{:.2}x", p.vs_static1d.median))
        });
    }
    let st = &bench.settings;
    let _ = write!(
        s,
        "\nTable 1. {} (after 1 warm-up run{}), {} x {} pixels, {} spp{}, {} BVH, backend {} on {}. \
         Render time = trace (any_hit) + ao_accumulate + shade, without reordering; \
         reorder time = keys + sort, c.s.d. or tile sort + gather.\n",
        timed_runs(st.runs),
        st.warm_up_at.map_or(String::new(), |[w, h]| format!(" at {w} x {h} pixels")),
        st.width,
        st.height,
        st.spp,
        st.scramble.caption(),
        st.bvh.first().map_or("cwbvh", String::as_str),
        st.backend,
        bench.adapter
    );
    if has_auto {
        s.push_str(
            "\nauto: `--order auto` (extension E9), its order chosen per frame from a probe of the frame and the cost \
             model calibrated from the cells of this run measured so far, this scene's included, with their \
             interleaved rounds' medians where they were timed in them (cost_model.json: all of them); its reorder \
             time includes the probe.\n",
        );
    }
    if has_rounds || has_paired {
        let _ = write!(
            s,
            "\nInterleaved rounds: the cells above but the bitonic ones measured again in {0} round(s) of one \
             frame each, every round in the opposite order of the last; each figure is the median over the rounds of `static-1d`'s reorder + \
             render over the cell's in the same round. The best fixed order of a column is the one with the \
             lowest median over those rounds; `auto`'s rows are `auto`, that order and `static-1d` measured in \
             {0} rounds of their own, the median of the other frame's reorder + render over `auto`'s (below \
             1.00x `auto` was slower). The cells above are minutes apart, a round's frames seconds.\n",
            st.key_rounds
        );
    }
    if let Some([w, h]) = st.bitonic_estimated_at {
        let _ = write!(
            s,
            "\n(est.): estimated, not measured at this size: the bitonic sort measured at {w} x {h} pixels ({} spp) \
             and scaled to this frame's keys by n log2(n)^2, the rest of the frame the radix cell's (the same \
             permutation); results.json's `estimate` has the numbers. `--full` measures every cell.\n",
            st.spp
        );
    }
    s.push_str(&trace_table(bench));
    s
}

/// The orders of the trace table and of Figure 6, each with the sort of
/// its cell; the cells of the interleaved rounds (`RoundCell`).
pub(super) const TRACE_ORDERS: [(&str, &str); 7] = [
    ("static-1d", "none"),
    ("static-3d", "none"),
    ("hash32", "radix"),
    ("hash192", "radix"),
    ("csd32", "radix"),
    ("tile-sort", "tile"),
    ("coherent-gen", "tile"),
];

/// AO rays traced per second (millions, at the median trace time) per
/// order and BVH layout: one row per scene and layout, with the layout's
/// size and build time.
pub(super) fn trace_table(bench: &BenchResults) -> String {
    let st = &bench.settings;
    let mut s = String::from("\n| scene | bvh | nodes | BVH MiB | build ms |");
    for (order, _) in TRACE_ORDERS {
        let _ = write!(s, " {order} Mrays/s |");
    }
    s.push_str("\n|---|---|---:|---:|---:|");
    s.push_str(&"---:|".repeat(TRACE_ORDERS.len()));
    s.push('\n');
    for sc in &bench.scenes {
        for bvh in &bench.settings.bvh {
            let Some(any) = sc.cells.iter().find(|c| &c.bvh == bvh) else { continue };
            let _ = write!(
                s,
                "| {} | {} | {} | {:.2} | {:.1} |",
                sc.label,
                bvh,
                any.bvh_nodes,
                any.bvh_bytes as f64 / (1u64 << 20) as f64,
                any.bvh_build_ms
            );
            for (order, sort) in TRACE_ORDERS {
                let mrays = layout_cell(sc, order, sort, bvh).map_or(f64::NAN, |c| c.mrays_per_s);
                let _ = write!(s, " {} |", fmt_mrays(mrays));
            }
            s.push('\n');
        }
    }
    let _ = write!(
        s,
        "\nTrace speed: AO Mrays/s of the any_hit pass per order (radix sort for the dynamic orders) and BVH layout, \
         at {} of the trace, {} x {} pixels, {} spp; BVH MiB = node + triangle buffers. \
         Every layout gives the same AO image.\n",
        if st.runs == 1 { "one timed run".to_string() } else { format!("the median of {} timed runs", st.runs) },
        st.width,
        st.height,
        st.spp
    );
    s
}

/// "Median of K timed runs", or "One timed run" for one (a single
/// sample, which the caption must not call a median).
fn timed_runs(runs: u32) -> String {
    if runs == 1 {
        "One timed run per cell".into()
    } else {
        format!("Median of {runs} timed runs")
    }
}

fn fmt_mrays(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}")
    } else {
        "n/a".into()
    }
}

pub(super) fn csv(bench: &BenchResults) -> String {
    let mut s = String::from(
        "scene,order,sort,bvh,render_ms,trace_ms,shade_ms,reorder_ms,total_ms,ao_rays,hit_pixels,mrays_per_s,ao_checksum,bvh_nodes,bvh_bytes,bvh_build_ms,estimated\n",
    );
    for sc in &bench.scenes {
        for c in sc.cells.iter().chain(sc.auto.as_ref().map(|a| &a.cell)) {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                csv_field(&sc.scene),
                c.order,
                c.sort,
                c.bvh,
                c.render_ms.median,
                c.trace_ms.median,
                c.shade_ms.median,
                c.reorder_ms.median,
                c.total_ms.median,
                c.ao_rays,
                c.hit_pixels,
                c.mrays_per_s,
                c.ao_checksum,
                c.bvh_nodes,
                c.bvh_bytes,
                c.bvh_build_ms,
                c.estimate.is_some()
            );
        }
    }
    s
}
