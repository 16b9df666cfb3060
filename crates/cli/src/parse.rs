//! Parsing of the command line's own value formats (the camera vectors,
//! number lists, `--light` values). Kept free of the CLI's other
//! dependencies (only glam and rayorder-core) so that the stable-Rust
//! fuzzer (`fuzz/`, target `cli`) can include this file as is.

use glam::Vec3;
use rayorder_core::light::{Light, LightKind};
use rayorder_core::settings::Order;
use rayorder_core::tile::{TileRect, TileSize};

/// `--order`: one of the fixed orders, or `auto` (extension E9: chosen per
/// frame from a probe and a cost model).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderChoice {
    /// This order.
    Fixed(Order),
    /// The order the probe and the cost model choose.
    Auto,
}

/// Parses `--order`: `auto` or an order's name.
pub fn parse_order(s: &str) -> Result<OrderChoice, String> {
    if s == "auto" {
        return Ok(OrderChoice::Auto);
    }
    s.parse::<Order>().map(OrderChoice::Fixed).map_err(|e| format!("{e}, auto"))
}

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

/// Parses one whole number `part` of a `what` value (no sign, no fraction).
fn parse_count(part: &str, what: &str) -> Result<u32, String> {
    let part = part.trim();
    if part.starts_with('-') {
        return Err(format!("{what}: `{part}` is negative"));
    }
    part.parse::<u32>().map_err(|e| format!("{what}: `{part}` is not a whole number: {e}"))
}

/// Parses `--tile WxH` (both at least 1).
pub fn parse_tile_size(s: &str) -> Result<TileSize, String> {
    let Some((w, h)) = s.split_once(['x', 'X']) else {
        return Err(format!("tile size: expected WxH (e.g. 256x256), got `{s}`"));
    };
    let (width, height) = (parse_count(w, "tile size")?, parse_count(h, "tile size")?);
    if width == 0 || height == 0 {
        return Err(format!("tile size: {width}x{height} has a zero side; a tile is at least 1x1 pixels"));
    }
    Ok(TileSize { width, height })
}

/// Parses `--tile-rect X,Y,W,H` (W and H at least 1; that it lies inside
/// the frame is checked with the frame's size).
pub fn parse_tile_rect(s: &str) -> Result<TileRect, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y, w, h] = parts.as_slice() else {
        return Err(format!("tile rectangle: expected X,Y,W,H (four whole numbers), got `{s}`"));
    };
    let what = "tile rectangle";
    let rect = TileRect {
        x: parse_count(x, what)?,
        y: parse_count(y, what)?,
        width: parse_count(w, what)?,
        height: parse_count(h, what)?,
    };
    if rect.is_empty() {
        return Err(format!("tile rectangle: {rect} is empty; it needs at least one pixel"));
    }
    Ok(rect)
}

/// Parses `--memory-budget`: bytes, or a whole number with `K`, `M` or `G`
/// (powers of 1024; `KiB`, `MiB`, `GiB` and a trailing `B` also read),
/// at least 1 byte.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let upper = t.to_ascii_uppercase();
    let digits = upper.trim_end_matches(|c: char| c.is_ascii_alphabetic());
    let unit = &upper[digits.len()..];
    let scale: u64 = match unit {
        "" | "B" => 1,
        "K" | "KB" | "KIB" => 1 << 10,
        "M" | "MB" | "MIB" => 1 << 20,
        "G" | "GB" | "GIB" => 1 << 30,
        _ => return Err(format!("memory budget: unknown unit `{unit}` in `{s}` (use bytes, K, M or G)")),
    };
    if digits.trim().starts_with('-') {
        return Err(format!("memory budget: `{s}` is negative"));
    }
    let n = digits.trim().parse::<u64>().map_err(|e| format!("memory budget: `{s}` is not a whole number: {e}"))?;
    let bytes = n.checked_mul(scale).ok_or_else(|| format!("memory budget: `{s}` is too large"))?;
    if bytes == 0 {
        return Err("memory budget: 0 bytes holds no tile".to_string());
    }
    Ok(bytes)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_values_parse_and_bad_ones_are_refused_with_a_reason() {
        assert_eq!(parse_tile_size("256x128"), Ok(TileSize { width: 256, height: 128 }));
        assert_eq!(parse_tile_size("1X1"), Ok(TileSize { width: 1, height: 1 }));
        for bad in ["0x4", "4x0", "-3x4", "4", "ax4", "4x4x4"] {
            assert!(parse_tile_size(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_tile_rect("1,2,3,4"), Ok(TileRect { x: 1, y: 2, width: 3, height: 4 }));
        for bad in ["1,2,0,4", "-1,2,3,4", "1,2,3", "1,2,3,4,5", "a,2,3,4"] {
            assert!(parse_tile_rect(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_bytes("512M"), Ok(512 << 20));
        assert_eq!(parse_bytes("2GiB"), Ok(2 << 30));
        assert_eq!(parse_bytes("65536"), Ok(65536));
        for bad in ["0", "0M", "-1G", "12Q", "G", "99999999999999999999G"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
    }
}
