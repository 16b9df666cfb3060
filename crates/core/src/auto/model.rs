//! The per-adapter cost model of `--order auto` (extension E9): what one
//! slot of reordering and one lockstep step of tracing cost on an adapter,
//! per order, sort and BVH layout, as `rayorder bench` measures them.
//!
//! A frame's predicted cost of an order is
//! `slots * (reorder_ns_per_slot + trace_ns_per_step * steps_per_slot)`,
//! with `steps_per_slot` the order's lockstep steps per slot in the frame's
//! probe ([`super::probe`]). Both coefficients are per order: the trace
//! coefficient absorbs what the lockstep model leaves out (memory
//! locality, and the probe's windows sorting fewer rays than the frame).
//!
//! The model is plain data (JSON, [`COST_MODEL_FORMAT`]); reading the file
//! is the caller's (this crate does no file I/O): [`resolve`] takes its
//! text, or why it could not be read, and always returns a model, with a
//! warning when it had to fall back to the built-in one.

use crate::report::AdapterReport;
use crate::settings::{BvhLayout, Order, SortAlgorithm};
use serde::{Deserialize, Serialize};

/// The `format` of a cost-model file this version reads and writes.
pub const COST_MODEL_FORMAT: &str = "rayorder-cost-model/1";

/// The built-in model of the GPU backend: `rayorder bench` on lavapipe
/// (llvmpipe, Mesa 22.3.6, 2 cores), used when no file is given.
const BUILTIN_GPU: &str = include_str!("builtin_gpu.json");
/// The built-in model of the CPU backend (`--backend cpu`, 2 threads).
const BUILTIN_CPU: &str = include_str!("builtin_cpu.json");

/// The cost of one order, sort and layout on one adapter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostEntry {
    /// The order.
    pub order: Order,
    /// The sort, for the orders that take `--sort` (`hash32`, `hash192`,
    /// `csd32`); absent for the others.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sort: Option<SortAlgorithm>,
    /// The BVH layout the trace traversed.
    pub bvh: BvhLayout,
    /// Reordering (`reorder_ms.total`) per AO ray slot, nanoseconds.
    pub reorder_ns_per_slot: f64,
    /// The AO trace (`trace_ms`) per lockstep step of the probe's model,
    /// nanoseconds.
    pub trace_ns_per_step: f64,
    /// The measured frames the entry is the median of.
    #[serde(default)]
    pub samples: u32,
}

/// A per-adapter cost model (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostModel {
    /// [`COST_MODEL_FORMAT`].
    pub format: String,
    /// The adapter it was measured on ([`adapter_identity`]).
    pub adapter: String,
    /// What measured it (the bench's command line, its date).
    #[serde(default)]
    pub made_by: String,
    /// Lanes per subgroup of the lockstep model it was calibrated with.
    pub lanes: u32,
    /// One entry per order, sort and layout measured.
    pub entries: Vec<CostEntry>,
}

/// One measured frame for [`CostModel::calibrate`]: a Table 1 cell of
/// `rayorder bench` and its scene's probe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationSample {
    /// The order.
    pub order: Order,
    /// The sort (for the orders that take one).
    pub sort: Option<SortAlgorithm>,
    /// The BVH layout.
    pub bvh: BvhLayout,
    /// AO ray slots of the frame (`hit_pixels * spp`).
    pub slots: u64,
    /// Measured reordering, ms.
    pub reorder_ms: f64,
    /// Measured AO trace, ms.
    pub trace_ms: f64,
    /// The order's lockstep steps per slot in the frame's probe.
    pub lockstep_steps_per_slot: f64,
}

/// Why a cost-model text was not used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CostModelError {
    /// Not JSON of the model's shape.
    #[error("not a cost model: {0}")]
    Parse(String),
    /// Another `format`.
    #[error("format `{0}`, expected `{COST_MODEL_FORMAT}`")]
    Format(String),
    /// A coefficient that is negative or not finite, or no entry.
    #[error("{0}")]
    Invalid(String),
}

impl CostModel {
    /// Parses and checks a model's JSON text.
    pub fn from_json(text: &str) -> Result<CostModel, CostModelError> {
        let model: CostModel = serde_json::from_str(text).map_err(|e| CostModelError::Parse(e.to_string()))?;
        if model.format != COST_MODEL_FORMAT {
            return Err(CostModelError::Format(model.format));
        }
        model.validate()?;
        Ok(model)
    }

    /// The model as JSON (what `rayorder bench` writes).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks that the model has entries and every coefficient is finite
    /// and not negative.
    pub fn validate(&self) -> Result<(), CostModelError> {
        if self.entries.is_empty() {
            return Err(CostModelError::Invalid("no entries".into()));
        }
        for e in &self.entries {
            for (name, v) in
                [("reorder_ns_per_slot", e.reorder_ns_per_slot), ("trace_ns_per_step", e.trace_ns_per_step)]
            {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(CostModelError::Invalid(format!("{} ({}): {name} is {v}", e.order, e.bvh)));
                }
            }
        }
        Ok(())
    }

    /// The built-in model of a backend (`"gpu"` or `"cpu"`).
    pub fn builtin(backend: &str) -> CostModel {
        let text = if backend == "cpu" { BUILTIN_CPU } else { BUILTIN_GPU };
        // The built-in files are checked by a test; an empty model prices
        // nothing and leaves `auto` at `static-1d`.
        CostModel::from_json(text).unwrap_or_else(|_| CostModel::empty(8))
    }

    /// A model with no entry, probing with `lanes`-wide subgroups: it
    /// prices nothing (every candidate `unpriced`), so a probe alone can
    /// be taken with it.
    pub fn empty(lanes: u32) -> CostModel {
        CostModel {
            format: COST_MODEL_FORMAT.into(),
            adapter: String::new(),
            made_by: String::new(),
            lanes,
            entries: Vec::new(),
        }
    }

    /// The entry of `order` (with `sort` for the orders that take one) in
    /// `bvh`: that exact entry, else the same order and sort in the other
    /// layout, else none (the order is not priced).
    pub fn entry(&self, order: Order, sort: SortAlgorithm, bvh: BvhLayout) -> Option<&CostEntry> {
        let sort = order.uses_sort_setting().then_some(sort);
        let same = |e: &&CostEntry| e.order == order && e.sort == sort;
        self.entries.iter().filter(same).find(|e| e.bvh == bvh).or_else(|| self.entries.iter().find(same))
    }

    /// A model from measured frames: per order, sort and layout, the
    /// median over the samples of reorder time per slot and of trace time
    /// per lockstep step (`slots * lockstep_steps_per_slot`). Samples with
    /// no slots or no steps are left out.
    pub fn calibrate(adapter: &str, lanes: u32, made_by: &str, samples: &[CalibrationSample]) -> CostModel {
        let mut entries: Vec<CostEntry> = Vec::new();
        let mut groups: Vec<(CalibrationSample, Vec<f64>, Vec<f64>)> = Vec::new();
        for s in samples.iter().filter(|s| s.slots > 0 && s.lockstep_steps_per_slot > 0.0) {
            let steps = s.slots as f64 * s.lockstep_steps_per_slot;
            let (reorder, trace) = (s.reorder_ms * 1e6 / s.slots as f64, s.trace_ms * 1e6 / steps);
            if !(reorder.is_finite() && trace.is_finite()) {
                continue;
            }
            match groups.iter_mut().find(|g| g.0.order == s.order && g.0.sort == s.sort && g.0.bvh == s.bvh) {
                Some(g) => {
                    g.1.push(reorder);
                    g.2.push(trace);
                }
                None => groups.push((*s, vec![reorder], vec![trace])),
            }
        }
        for (s, reorder, trace) in groups {
            entries.push(CostEntry {
                order: s.order,
                sort: s.sort,
                bvh: s.bvh,
                reorder_ns_per_slot: median(reorder.clone()).max(0.0),
                trace_ns_per_step: median(trace).max(0.0),
                samples: reorder.len() as u32,
            });
        }
        CostModel { format: COST_MODEL_FORMAT.into(), adapter: adapter.into(), made_by: made_by.into(), lanes, entries }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The identity a cost model is tied to: `cpu` for the CPU backend, else
/// the adapter's name, driver and backend (another driver version is
/// another adapter: its costs differ).
pub fn adapter_identity(backend: &str, adapter: Option<&AdapterReport>) -> String {
    match adapter {
        Some(a) if backend != "cpu" => format!("{} | {} | {}", a.name, a.driver, a.backend),
        _ => "cpu".into(),
    }
}

/// The model a frame uses, where it came from, and why it is not the file's.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedModel {
    /// The model.
    pub model: CostModel,
    /// `file PATH` or `built-in (BACKEND)`.
    pub source: String,
    /// Set when a file was given but not used (missing, unreadable,
    /// malformed, or made on another adapter): what went wrong.
    pub warning: Option<String>,
}

/// The model of a frame on `backend` (`"gpu"`, `"cpu"`) and `adapter`
/// ([`adapter_identity`]): `file` is the path given and its text, or why
/// it could not be read; `None` when no file was given. A file that cannot
/// be used gives the built-in model and a warning, never an error.
pub fn resolve(file: Option<(&str, Result<String, String>)>, backend: &str, adapter: &str) -> ResolvedModel {
    let builtin = || CostModel::builtin(backend);
    let fallback = |path: &str, why: String| ResolvedModel {
        model: builtin(),
        source: format!("built-in ({backend})"),
        warning: Some(format!("cost model {path}: {why}; using the built-in model")),
    };
    match file {
        None => ResolvedModel { model: builtin(), source: format!("built-in ({backend})"), warning: None },
        Some((path, Err(why))) => fallback(path, why),
        Some((path, Ok(text))) => match CostModel::from_json(&text) {
            Err(e) => fallback(path, e.to_string()),
            Ok(model) if model.adapter != adapter => {
                fallback(path, format!("made on `{}`, this frame runs on `{adapter}`", model.adapter))
            }
            Ok(model) => ResolvedModel { model, source: format!("file {path}"), warning: None },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_models_parse_and_price_every_order_in_both_layouts() {
        for backend in ["gpu", "cpu"] {
            let m = CostModel::from_json(if backend == "cpu" { BUILTIN_CPU } else { BUILTIN_GPU }).unwrap();
            for order in Order::ALL {
                for bvh in BvhLayout::ALL {
                    assert!(m.entry(order, SortAlgorithm::Radix, bvh).is_some(), "{backend}: {order} {bvh}");
                }
            }
        }
    }

    #[test]
    fn calibration_takes_medians_per_order_and_round_trips() {
        let s = |order, reorder_ms, trace_ms| CalibrationSample {
            order,
            sort: order.uses_sort_setting().then_some(SortAlgorithm::Radix),
            bvh: BvhLayout::Cwbvh,
            slots: 1_000_000,
            reorder_ms,
            trace_ms,
            lockstep_steps_per_slot: 50.0,
        };
        let samples = [
            s(Order::Static1d, 0.0, 100.0),
            s(Order::Static1d, 0.0, 300.0),
            s(Order::Static1d, 0.0, 200.0),
            s(Order::Hash32, 400.0, 50.0),
        ];
        let m = CostModel::calibrate("cpu", 8, "test", &samples);
        let e = m.entry(Order::Static1d, SortAlgorithm::Bitonic, BvhLayout::Bvh2).unwrap();
        assert_eq!((e.samples, e.reorder_ns_per_slot, e.trace_ns_per_step), (3, 0.0, 4.0));
        let e = m.entry(Order::Hash32, SortAlgorithm::Radix, BvhLayout::Cwbvh).unwrap();
        assert_eq!((e.reorder_ns_per_slot, e.trace_ns_per_step), (400.0, 1.0));
        assert!(m.entry(Order::Hash32, SortAlgorithm::Bitonic, BvhLayout::Cwbvh).is_none());
        assert_eq!(CostModel::from_json(&m.to_json()).unwrap(), m);
    }

    #[test]
    fn a_file_that_cannot_be_used_gives_the_builtin_model_and_a_warning() {
        let good = CostModel::calibrate(
            "gpu-a",
            8,
            "",
            &[CalibrationSample {
                order: Order::Static1d,
                sort: None,
                bvh: BvhLayout::Cwbvh,
                slots: 10,
                reorder_ms: 0.0,
                trace_ms: 1.0,
                lockstep_steps_per_slot: 2.0,
            }],
        );
        let used = resolve(Some(("m.json", Ok(good.to_json()))), "gpu", "gpu-a");
        assert_eq!((used.model, used.warning, used.source.as_str()), (good.clone(), None, "file m.json"));
        let none = resolve(None, "gpu", "gpu-a");
        assert_eq!((none.warning, none.model), (None, CostModel::builtin("gpu")));
        let bad_value = good.to_json().replace("\"trace_ns_per_step\": 50000.0", "\"trace_ns_per_step\": -1.0");
        assert_ne!(bad_value, good.to_json());
        for (file, why) in [
            (Err("No such file or directory".to_string()), "No such file"),
            (Ok("{ not json".to_string()), "not a cost model"),
            (Ok(good.to_json().replace(COST_MODEL_FORMAT, "other/9")), "format `other/9`"),
            (Ok(bad_value), "trace_ns_per_step is -1"),
            (Ok(good.to_json().replace("gpu-a", "gpu-b")), "made on `gpu-b`"),
        ] {
            let r = resolve(Some(("m.json", file)), "gpu", "gpu-a");
            let warning = r.warning.unwrap_or_default();
            assert!(warning.starts_with("cost model m.json: ") && warning.contains(why), "{warning}");
            assert_eq!(r.model, CostModel::builtin("gpu"));
            assert_eq!(r.source, "built-in (gpu)");
        }
    }
}
