// AO ratio visible / N for shade.wgsl and shade_lit.wgsl (spec section 4):
// computed by integer long division and rounded once to nearest even, so it
// is bit-identical to the CPU's IEEE f32 division (WGSL allows 2.5 ulp for
// `/`). CPU twin: the f32 division in `rayorder_core::passes::shade`.

// num / den correctly rounded to f32 (ties to even), for num <= den < 2^31.
fn ratio(num: u32, den: u32) -> f32 {
    if (num == 0u) {
        return 0.0;
    }
    if (num >= den) {
        return 1.0;
    }
    // Normalise: r in [den, 2 den), value = 2^-e * r / den.
    var r = num;
    var e = 0u;
    while (r < den) {
        r = r << 1u;
        e = e + 1u;
    }
    // 24 quotient bits.
    var q = 0u;
    for (var i = 0u; i < 24u; i = i + 1u) {
        q = q << 1u;
        if (r >= den) {
            q = q | 1u;
            r = r - den;
        }
        r = r << 1u;
    }
    // r = 2 * remainder: round to nearest, ties to even.
    if (r > den || (r == den && (q & 1u) == 1u)) {
        q = q + 1u;
    }
    // q * 2^(-e - 23); e <= 31, so the power of two is a normal f32.
    let scale = bitcast<f32>((127u - e - 23u) << 23u);
    return f32(q) * scale;
}
