//! Parsing of the command line's own value formats (the camera vectors).
//! Kept free of the CLI's other dependencies (only glam) so that the
//! stable-Rust fuzzer (`fuzz/`, target `cli`) can include this file as is.

use glam::Vec3;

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
