//! WGSL sources: one file per pass under `shaders/`, shared structs under
//! `shaders/shared/`. WGSL has no include, so a pass names the shared
//! files it needs on its first line, `// requires: shared/a.wgsl shared/b.wgsl`,
//! and [`compose`] prepends them. Errors are mapped back to the original
//! file and line.

use crate::context::GpuError;

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

/// The text of `path` (relative to `shaders/`).
pub fn source(path: &str) -> Result<&'static str, GpuError> {
    SOURCES
        .iter()
        .find(|(p, _)| *p == path)
        .map(|(_, s)| *s)
        .ok_or_else(|| GpuError::Shader(format!("shaders/{path}: no such shader")))
}

/// The shared files a source names on its `// requires:` first line.
pub fn requires(text: &str) -> Vec<&str> {
    text.lines()
        .next()
        .and_then(|l| l.trim().strip_prefix("// requires:"))
        .map(|r| r.split_whitespace().collect())
        .unwrap_or_default()
}

/// A composed shader: the text handed to wgpu, and which original file
/// each range of its lines came from.
#[derive(Clone, Debug)]
pub struct Composed {
    /// The pass file (relative to `shaders/`).
    pub path: String,
    /// Shared files first, then the pass.
    pub text: String,
    /// `(first composed line (1-based), file, line count)` per part.
    pub parts: Vec<(u32, String, u32)>,
}

impl Composed {
    /// Maps a 1-based line of the composed text to `(file, line)`.
    pub fn origin(&self, line: u32) -> (String, u32) {
        for (start, file, count) in &self.parts {
            if line >= *start && line < start + count {
                return (format!("shaders/{file}"), line - start + 1);
            }
        }
        (format!("shaders/{}", self.path), line)
    }
}

/// Prepends the shared files that `path` requires (each once, in order).
pub fn compose(path: &str) -> Result<Composed, GpuError> {
    compose_with(path, &[])
}

/// [`compose`] with some required shared files replaced: `(named, used)`
/// pairs. The trace passes require `shared/bvh.wgsl` (the binary layout)
/// and are compiled for the wide layout with it replaced by
/// `shared/cwbvh.wgsl`, which defines the same node binding and traversal
/// function (`crates/gpu/src/passes/trace.rs`).
pub fn compose_with(path: &str, swaps: &[(&str, &str)]) -> Result<Composed, GpuError> {
    let main = source(path)?;
    let mut text = String::new();
    let mut parts = Vec::new();
    let mut line = 1u32;
    let mut push = |file: &str, body: &str, text: &mut String| {
        let count = body.lines().count() as u32;
        parts.push((line, file.to_string(), count));
        text.push_str(body);
        if !body.ends_with('\n') {
            text.push('\n');
        }
        line += count;
    };
    let mut seen = Vec::new();
    for dep in requires(main) {
        let dep = swaps.iter().find(|(named, _)| *named == dep).map_or(dep, |&(_, used)| used);
        if !seen.contains(&dep) {
            seen.push(dep);
            push(dep, source(dep)?, &mut text);
        }
    }
    push(path, main, &mut text);
    Ok(Composed { path: path.to_string(), text, parts })
}

/// Parses and validates a composed shader with naga, returning an error
/// that names the original file and line.
pub fn validate(composed: &Composed) -> Result<naga::Module, GpuError> {
    let module = naga::front::wgsl::parse_str(&composed.text).map_err(|e| {
        let (file, line) = e.location(&composed.text).map(|l| composed.origin(l.line_number)).unwrap_or_default();
        GpuError::Shader(format!("{file}:{line}: WGSL parse error: {}", e.message()))
    })?;
    let mut validator =
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
    validator.validate(&module).map_err(|e| {
        let (file, line) = e.location(&composed.text).map(|l| composed.origin(l.line_number)).unwrap_or_default();
        GpuError::Shader(format!("{file}:{line}: WGSL validation error: {}", e.as_inner()))
    })?;
    Ok(module)
}
