//! naga parses and validates every WGSL file, so a shader error fails
//! `cargo test` with its file and line rather than at the first dispatch.

use rayorder_gpu::shader;
use std::path::Path;

fn wgsl_files(dir: &Path, prefix: &str, out: &mut Vec<String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type().unwrap().is_dir() {
            wgsl_files(&entry.path(), &format!("{prefix}{name}/"), out);
        } else if name.ends_with(".wgsl") {
            out.push(format!("{prefix}{name}"));
        }
    }
}

#[test]
fn every_wgsl_file_is_embedded_and_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
    let mut files = Vec::new();
    wgsl_files(&dir, "", &mut files);
    files.sort();
    let mut embedded: Vec<String> = shader::SOURCES.iter().map(|(p, _)| p.to_string()).collect();
    embedded.sort();
    assert_eq!(files, embedded, "shader::SOURCES must list every file under shaders/");
    let mut errors = Vec::new();
    for (path, text) in shader::SOURCES {
        // The embedded text is the file's text.
        assert_eq!(std::fs::read_to_string(dir.join(path)).unwrap(), *text, "{path} is stale");
        if path.starts_with("shared/") {
            continue; // validated as part of the passes that require them
        }
        match shader::compose(path).and_then(|c| shader::validate(&c)) {
            Ok(_) => {}
            Err(e) => errors.push(e.to_string()),
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

#[test]
fn errors_name_the_original_file_and_line() {
    let composed = shader::compose("primary_rays.wgsl").unwrap();
    // Line 1 of the composed text is line 1 of the first shared file.
    let (file, line) = composed.origin(1);
    assert_eq!((file.as_str(), line), ("shaders/shared/dispatch.wgsl", 1));
    let last = composed.text.lines().count() as u32;
    let (file, _) = composed.origin(last);
    assert_eq!(file, "shaders/primary_rays.wgsl");
}
