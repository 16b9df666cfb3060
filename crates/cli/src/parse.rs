//! Parsing of the command line's own value formats (the camera vectors,
//! number lists, `--light` values). Kept free of the CLI's other
//! dependencies (only glam and rayorder-core) so that the stable-Rust
//! fuzzer (`fuzz/`, target `cli`) can include this file as is.

use glam::Vec3;
use rayorder_core::light::{Light, LightKind};

/// Parses `x,y,z` into a finite vector.
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected x,y,z (three comma-separated numbers), got `{s}`"));
    }
    let mut v = [0f32; 3];
    for (out, p) in v.iter_mut().zip(&parts) {
        *out = p.parse::<f32>().map_err(|e| format!("`{p}` is not a number: {e}"))?;
        if !out.is_finite() {
            return Err(format!("`{p}` is not finite"));
        }
    }
    Ok(Vec3::from_array(v))
}

/// Parses `r,g,b` or a number list of `n` finite values.
pub fn parse_numbers(s: &str, n: usize, what: &str) -> Result<Vec<f32>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != n {
        return Err(format!("{what}: expected {n} comma-separated numbers, got `{s}`"));
    }
    parts
        .iter()
        .map(|p| {
            let v = p.parse::<f32>().map_err(|e| format!("{what}: `{p}` is not a number: {e}"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{what}: `{p}` is not finite"))
            }
        })
        .collect()
}

/// Parses a `--light` value (syntax in `RenderArgs::lights` and
/// docs/spec-extensions.md E1) into a checked light.
pub fn parse_light(s: &str) -> Result<Light, String> {
    let fields: Vec<&str> = s.split(':').collect();
    let vec3 = |i: usize, what: &str| -> Result<Vec3, String> {
        let f = fields.get(i).ok_or_else(|| format!("`{s}`: missing {what}"))?;
        parse_vec3(f).map_err(|e| format!("`{s}`: {what}: {e}"))
    };
    let kind = fields[0];
    let first_opt = match kind {
        "directional" | "point" => 2,
        "spot" => 3,
        _ => return Err(format!("`{s}`: light kind must be directional, point or spot")),
    };
    let intensity = match fields.get(first_opt) {
        Some(t) => parse_numbers(t, 1, "intensity")?[0],
        None => 1.0,
    };
    let color = match fields.get(first_opt + 1) {
        Some(t) => {
            let c = parse_numbers(t, 3, "colour")?;
            [c[0], c[1], c[2]]
        }
        None => [1.0; 3],
    };
    let extra = fields.get(first_opt + 2);
    if fields.len() > first_opt + 3 || (kind == "directional" && extra.is_some()) {
        return Err(format!("`{s}`: too many fields"));
    }
    let light = match kind {
        "directional" => Light::directional(vec3(1, "direction")?, intensity, color),
        "point" => {
            let mut l = Light::point(vec3(1, "position")?, intensity, color);
            if let Some(r) = extra {
                l.range = Some(parse_numbers(r, 1, "range")?[0]);
            }
            l
        }
        _ => {
            let (inner, outer) = match extra {
                Some(c) => {
                    let c = parse_numbers(c, 2, "cone angles")?;
                    (c[0], c[1])
                }
                None => (0.0, 45.0),
            };
            Light {
                kind: LightKind::Spot { inner_cone: inner.to_radians(), outer_cone: outer.to_radians() },
                position: vec3(1, "position")?,
                direction: vec3(2, "direction")?,
                color,
                intensity,
                range: None,
            }
        }
    };
    light.validate().map_err(|e| format!("`{s}`: {e}"))?;
    Ok(light)
}
