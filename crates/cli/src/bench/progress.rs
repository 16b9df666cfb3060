//! The bench's progress bar (issue 15 item 4): frames done of the run's
//! frames, the step being measured (a Table 1 cell, a study of a scene),
//! and the time left, estimated from the steps already done.
//!
//! Steps differ by orders of magnitude (a bitonic sort of 16.7M keys
//! against a static order), so the estimate is not frames times a mean
//! frame time: each step has a `work` (AO rays it traces, the best a priori
//! measure of its cost) and a `kind` (e.g. `hash32/bitonic`); a step left
//! to do is estimated at the seconds per unit of work of the steps of its
//! kind already done (another scene's), else of every step done. The step
//! under way is estimated from its own frames once one is done.

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// One step of a run, as the plan lists them.
#[derive(Clone, Debug)]
pub(super) struct Step {
    /// What the bar shows, e.g. `city: hash32 (bitonic, cwbvh)`.
    pub(super) name: String,
    /// Steps of one kind cost alike per unit of work.
    pub(super) kind: String,
    /// Frames the step renders (the bar's unit).
    pub(super) frames: u64,
    /// AO rays the step traces over all its frames.
    pub(super) work: f64,
}

/// What the estimate knows: the plan, and the times of the steps done.
struct Model {
    steps: Vec<Step>,
    /// Steps not yet done (neither measured nor found in a resumed folder).
    pending: Vec<bool>,
    /// The step under way: its index, start and bar position at the start.
    current: Option<(usize, Instant, u64)>,
    /// Seconds and work of the steps done this session, by kind.
    by_kind: HashMap<String, (f64, f64)>,
    /// The same over every kind.
    all: (f64, f64),
}

impl Model {
    /// Seconds per unit of work for a step of `kind`: its kind's, else
    /// every step's, else (nothing done yet) `current`'s, the step under
    /// way's so far; `None` while nothing is known.
    fn rate(&self, kind: &str, current: Option<f64>) -> Option<f64> {
        let (secs, work) = self.by_kind.get(kind).copied().unwrap_or(self.all);
        if work > 0.0 {
            Some(secs / work)
        } else {
            current
        }
    }

    /// The rate of the step under way from its frames done, with the bar
    /// at `pos`.
    fn current_rate(&self, pos: u64) -> Option<f64> {
        let (index, started, start_pos) = self.current?;
        let step = self.steps.get(index)?;
        let done = pos.saturating_sub(start_pos).min(step.frames);
        let work = step.work * done as f64 / step.frames.max(1) as f64;
        (done > 0 && work > 0.0).then(|| started.elapsed().as_secs_f64() / work)
    }

    /// Seconds left, with the bar at `pos`; `None` while nothing is known.
    fn seconds_left(&self, pos: u64) -> Option<f64> {
        let current = self.current_rate(pos);
        let mut left = 0.0;
        for (i, step) in self.steps.iter().enumerate() {
            if !self.pending[i] {
                continue;
            }
            match self.current {
                Some((c, started, start_pos)) if c == i => {
                    let done = pos.saturating_sub(start_pos).min(step.frames);
                    let elapsed = started.elapsed().as_secs_f64();
                    left += if done > 0 {
                        elapsed / done as f64 * (step.frames - done) as f64
                    } else {
                        (self.rate(&step.kind, current)? * step.work - elapsed).max(0.0)
                    };
                }
                _ => left += self.rate(&step.kind, current)? * step.work,
            }
        }
        Some(left)
    }
}

/// The progress bar of a run and its estimate of the time left.
pub(super) struct Progress {
    bar: ProgressBar,
    model: Arc<Mutex<Model>>,
}

impl Progress {
    /// A bar over every frame of `steps`, on stderr.
    pub(super) fn new(steps: Vec<Step>) -> Result<Progress> {
        let frames = steps.iter().map(|s| s.frames).sum();
        let pending = vec![true; steps.len()];
        let model =
            Arc::new(Mutex::new(Model { steps, pending, current: None, by_kind: HashMap::new(), all: (0.0, 0.0) }));
        let bar = ProgressBar::with_draw_target(Some(frames), ProgressDrawTarget::stderr());
        let shared = Arc::clone(&model);
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} frames, {time_left}  {msg}")
                .context("progress bar template")?
                .with_key("time_left", move |state: &ProgressState, w: &mut dyn std::fmt::Write| {
                    let left = lock(&shared).seconds_left(state.pos());
                    let _ = match left {
                        Some(secs) => write!(w, "about {} left", fmt_duration(secs)),
                        None => write!(w, "time left: after the first frame"),
                    };
                })
                .progress_chars("=> "),
        );
        // Redraw every second, so that the time left counts down between
        // frames (one frame may take a minute).
        bar.enable_steady_tick(Duration::from_secs(1));
        Ok(Progress { bar, model })
    }

    /// The bar, for the steps' own messages and frame counts.
    pub(super) fn bar(&self) -> &ProgressBar {
        &self.bar
    }

    /// Starts step `index`; ends the one under way, if any.
    pub(super) fn begin(&self, index: usize) {
        self.end();
        // The bar draws through the model's lock: never call it holding it.
        let name = lock(&self.model).steps.get(index).map(|s| s.name.clone());
        if let Some(name) = name {
            self.bar.set_message(name);
        }
        let pos = self.bar.position();
        lock(&self.model).current = Some((index, Instant::now(), pos));
    }

    /// Ends the step under way: its time joins the estimate.
    pub(super) fn end(&self) {
        let mut m = lock(&self.model);
        let Some((index, started, _)) = m.current.take() else { return };
        let secs = started.elapsed().as_secs_f64();
        let Some(step) = m.steps.get(index).cloned() else { return };
        if let Some(p) = m.pending.get_mut(index) {
            *p = false;
        }
        let entry = m.by_kind.entry(step.kind).or_insert((0.0, 0.0));
        entry.0 += secs;
        entry.1 += step.work;
        m.all.0 += secs;
        m.all.1 += step.work;
    }

    /// Step `index` is already done (found in a resumed folder): its
    /// frames count as done, and it takes no time.
    pub(super) fn skip(&self, index: usize) {
        let frames = {
            let mut m = lock(&self.model);
            let frames = m.steps.get(index).map_or(0, |s| s.frames);
            match m.pending.get_mut(index) {
                Some(p) if *p => {
                    *p = false;
                    frames
                }
                _ => 0,
            }
        };
        self.bar.inc(frames);
    }

    /// Ends the last step and clears the bar.
    pub(super) fn finish(&self) {
        self.end();
        self.bar.finish_and_clear();
    }
}

/// The model, also when a thread panicked while holding it (the numbers
/// are still the best there are).
fn lock(model: &Mutex<Model>) -> MutexGuard<'_, Model> {
    model.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// `1h 02m`, `12m 30s`, `45s`.
pub(super) fn fmt_duration(secs: f64) -> String {
    let s = secs.max(0.0).round() as u64;
    let mut out = String::new();
    if s >= 3600 {
        let _ = write!(out, "{}h {:02}m", s / 3600, s % 3600 / 60);
    } else if s >= 60 {
        let _ = write!(out, "{}m {:02}s", s / 60, s % 60);
    } else {
        let _ = write!(out, "{s}s");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(steps: &[(&str, f64)]) -> Model {
        let steps: Vec<Step> =
            steps.iter().map(|&(kind, work)| Step { name: kind.into(), kind: kind.into(), frames: 2, work }).collect();
        let pending = vec![true; steps.len()];
        Model { steps, pending, current: None, by_kind: HashMap::new(), all: (0.0, 0.0) }
    }

    #[test]
    fn a_step_left_is_estimated_from_its_kind_else_from_every_step() {
        let mut m = model(&[("radix", 10.0), ("bitonic", 10.0), ("radix", 20.0), ("bitonic", 20.0), ("keys", 5.0)]);
        assert_eq!(m.seconds_left(0), None, "nothing done: nothing known");
        // The first two steps took 1 s (radix) and 9 s (bitonic).
        m.pending[0] = false;
        m.pending[1] = false;
        m.by_kind.insert("radix".into(), (1.0, 10.0));
        m.by_kind.insert("bitonic".into(), (9.0, 10.0));
        m.all = (10.0, 20.0);
        // radix 20 * 0.1 + bitonic 20 * 0.9 + keys (no kind yet) 5 * 0.5.
        let left = m.seconds_left(4).unwrap();
        assert!((left - (2.0 + 18.0 + 2.5)).abs() < 1e-9, "{left}");
    }

    #[test]
    fn durations_read_as_hours_minutes_seconds() {
        assert_eq!(fmt_duration(45.2), "45s");
        assert_eq!(fmt_duration(750.0), "12m 30s");
        assert_eq!(fmt_duration(3720.0), "1h 02m");
    }
}
