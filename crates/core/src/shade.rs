//! Dot-normal shading and sRGB encoding (spec section 5).

/// Linear to sRGB transfer function (IEC 61966-2-1).
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear colour component to an 8-bit sRGB value: clamp to `[0, 1]`,
/// encode, round to nearest (spec section 5). NaN maps to 0.
pub fn encode_srgb8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (linear_to_srgb(c) * 255.0).round() as u8
}

/// The shaded colour of a hit pixel: `albedo * max(0, dot(ns, -dir)) * ao`
/// (spec section 5, "dot-normal" shading).
pub fn dot_normal(albedo: [f32; 3], cos_view: f32, ao: f32) -> [f32; 3] {
    let s = cos_view * ao;
    [albedo[0] * s, albedo[1] * s, albedo[2] * s]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_endpoints_and_clamping() {
        assert_eq!(encode_srgb8(0.0), 0);
        assert_eq!(encode_srgb8(1.0), 255);
        assert_eq!(encode_srgb8(2.0), 255);
        assert_eq!(encode_srgb8(-1.0), 0);
        assert_eq!(encode_srgb8(f32::NAN), 0);
        // 0.5 linear is 0.7354 sRGB -> 187.5 -> 188.
        assert_eq!(encode_srgb8(0.5), 188);
    }
}
