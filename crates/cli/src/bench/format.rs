//! How the bench's Markdown and CSV files write numbers and fields.

pub(super) fn fmt_ms(ms: f64) -> String {
    if !ms.is_finite() {
        "n/a".into()
    } else if ms >= 100.0 {
        format!("{ms:.0} ms")
    } else if ms >= 10.0 {
        format!("{ms:.1} ms")
    } else if ms >= 1.0 {
        format!("{ms:.2} ms")
    } else {
        format!("{ms:.3} ms")
    }
}

/// `median of K runs`, or `one timed run` (the studies under `--quick`).
pub(super) fn timed_runs(runs: u32) -> String {
    if runs == 1 {
        "one timed run".to_string()
    } else {
        format!("median of {runs} runs")
    }
}

pub(super) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
