//! The `--scene` values of `rayorder bench`: a path or `builtin:NAME`,
//! perhaps with a camera of its own after a `#`, and the file-name stem
//! (label) of each scene's images.

use anyhow::{bail, Context, Result};
use std::path::Path;

use crate::args::CameraArgs;
use crate::parse::parse_vec3;

/// Splits a `--scene` value into the path and its own camera (see
/// `BenchArgs::scenes`: `PATH#eye=..;target=..;up=..;vfov=..`). A `#` not
/// followed by `key=value` pairs is part of the path.
pub(super) fn split_scene_spec(spec: &str) -> Result<(String, CameraArgs)> {
    let Some((path, cam)) = spec.rsplit_once('#').filter(|(_, c)| c.contains('=')) else {
        return Ok((spec.to_string(), CameraArgs::default()));
    };
    let mut out = CameraArgs::default();
    for item in cam.split(';').map(str::trim).filter(|i| !i.is_empty()) {
        let (key, value) = item.split_once('=').with_context(|| format!("`{item}` in {spec}: expected key=value"))?;
        let vec = || parse_vec3(value).map_err(|e| anyhow::anyhow!("{key} in {spec}: {e}"));
        match key.trim() {
            "eye" => out.eye = Some(vec()?),
            "target" => out.target = Some(vec()?),
            "up" => out.up = Some(vec()?),
            "vfov" => {
                let v: f32 =
                    value.trim().parse().with_context(|| format!("vfov in {spec}: `{value}` is not a number"))?;
                if !(v.is_finite() && v > 0.0 && v < 180.0) {
                    bail!("vfov in {spec}: {v} is outside (0, 180) degrees");
                }
                out.vfov = Some(v);
            }
            other => bail!("`{other}` in {spec}: the camera keys are eye, target, up, vfov"),
        }
    }
    Ok((path.to_string(), out))
}

/// A file-name stem for a scene: the built-in's name, or the file stem.
pub(super) fn scene_label(spec: &str) -> String {
    let spec = split_scene_spec(spec).map_or_else(|_| spec.to_string(), |(path, _)| path);
    let spec = spec.as_str();
    let raw = spec
        .strip_prefix("builtin:")
        .map(str::to_string)
        .unwrap_or_else(|| Path::new(spec).file_stem().map_or(spec.to_string(), |s| s.to_string_lossy().into_owned()));
    let label: String =
        raw.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    if label.is_empty() {
        "scene".to_string()
    } else {
        label
    }
}

/// The label of every scene, a repeated one numbered from 2 (`city`, `city-2`).
pub(super) fn unique_labels(scenes: &[String]) -> Vec<String> {
    let mut labels: Vec<String> = Vec::new();
    for spec in scenes {
        let mut label = scene_label(spec);
        let base = label.clone();
        let mut i = 2;
        while labels.contains(&label) {
            label = format!("{base}-{i}");
            i += 1;
        }
        labels.push(label);
    }
    labels
}

#[cfg(test)]
mod tests {
    #[test]
    fn scene_specs_carry_their_own_camera() {
        use super::split_scene_spec;
        use crate::args::CameraArgs;
        let (path, cam) = split_scene_spec("a/sibenik.obj#eye=-17,-11,0;target=0,-8,0;vfov=60").unwrap();
        assert_eq!(path, "a/sibenik.obj");
        assert_eq!(cam.eye, Some(glam::Vec3::new(-17.0, -11.0, 0.0)));
        assert_eq!(cam.target, Some(glam::Vec3::new(0.0, -8.0, 0.0)));
        assert_eq!((cam.up, cam.vfov), (None, Some(60.0)));
        assert_eq!(split_scene_spec("builtin:city").unwrap(), ("builtin:city".to_string(), CameraArgs::default()));
        assert_eq!(split_scene_spec("odd#name.obj").unwrap().0, "odd#name.obj");
        for bad in ["x.obj#eye=1,2", "x.obj#fov=3", "x.obj#vfov=200", "x.obj#eye=a,b,c"] {
            assert!(split_scene_spec(bad).is_err(), "{bad}");
        }
        assert_eq!(super::scene_label("a/sibenik.obj#vfov=60"), "sibenik");
    }

    #[test]
    fn scene_labels_are_file_safe() {
        assert_eq!(super::scene_label("builtin:city"), "city");
        assert_eq!(super::scene_label("/a/b/my scene.obj"), "my_scene");
    }

    #[test]
    fn repeated_scenes_get_numbered_labels() {
        let scenes = ["builtin:city", "builtin:city", "x/city.obj"].map(String::from);
        assert_eq!(super::unique_labels(&scenes), ["city", "city-2", "city-3"]);
    }
}
