// Needs shared/keys.wgsl, shared/key_hash.wgsl and shared/octahedral.wgsl before it in the requires line.
// The key families of extension E7 (docs/spec-extensions.md; issue 13's
// key zoo), shared by `keys.wgsl` (keys of ray records) and
// `hit_keys.wgsl` (keys of rays made in registers). CPU twins in
// `rayorder_core::key_zoo`: `spread` (`spread_bits` of `key_hash.wgsl`), `octant`,
// `octahedral16` (both in `octahedral.wgsl`), `zoo_key32`, `zoo_key64`, line by line. Integer and
// exactly rounded f32 operations only (no division of floats), so both
// sides give the same bits.

// The family (`KeyFamily::index`): 0 origin, 1 octant, 2 octahedral,
// 3 origin-dir, 4 two-point. A pipeline constant: one pipeline per family.
override KEY_FAMILY: u32 = 0u;

// The 6-D Morton code of the origin and the second point (two-point: the
// end point o + (t_max d); origin-dir: (d + 1) / 2), `bits` a component.
// `salt` is 0 (the host writes it so): the product passes through an
// integer operation the compiler cannot see through, so it is never fused
// with the sum into an FMA (the CPU twin rounds both).
fn zoo_morton6(o: vec3<f32>, d: vec3<f32>, t_max: f32, bits: u32, salt: u32) -> vec2<u32> {
    let t = translate(o);
    var second: vec3<f32>;
    if (KEY_FAMILY == 4u) {
        let step = bitcast<vec3<f32>>(bitcast<vec3<u32>>(d * t_max) ^ vec3<u32>(salt));
        second = translate(o + step);
    } else {
        second = (d + vec3<f32>(1.0)) * 0.5;
    }
    return spread_bits(quantize(t.x, bits), 0u, bits, 6u) | spread_bits(quantize(t.y, bits), 1u, bits, 6u)
        | spread_bits(quantize(t.z, bits), 2u, bits, 6u) | spread_bits(quantize(second.x, bits), 3u, bits, 6u)
        | spread_bits(quantize(second.y, bits), 4u, bits, 6u) | spread_bits(quantize(second.z, bits), 5u, bits, 6u);
}

// The 32-bit key of family KEY_FAMILY of the ray (o, d, t_max).
fn zoo_key32(o: vec3<f32>, d: vec3<f32>, t_max: f32, salt: u32) -> u32 {
    switch KEY_FAMILY {
        case 0u: {
            let t = translate(o);
            return (spread_bits(quantize(t.x, 10u), 0u, 10u, 3u) | spread_bits(quantize(t.y, 10u), 1u, 10u, 3u)
                | spread_bits(quantize(t.z, 10u), 2u, 10u, 3u)).x;
        }
        case 1u: {
            return zoo_octant(d);
        }
        case 2u: {
            let uv = zoo_octahedral16(d);
            return part1by1(uv.x) | (part1by1(uv.y) << 1u);
        }
        default: {
            return zoo_morton6(o, d, t_max, 5u, salt).x;
        }
    }
}

// The 64-bit key of family KEY_FAMILY as (low word, high word); the
// 32-bit key zero-extended for the direction-only families.
fn zoo_key64(o: vec3<f32>, d: vec3<f32>, t_max: f32, salt: u32) -> vec2<u32> {
    switch KEY_FAMILY {
        case 0u: {
            let t = translate(o);
            return spread_bits(quantize(t.x, 21u), 0u, 21u, 3u) | spread_bits(quantize(t.y, 21u), 1u, 21u, 3u)
                | spread_bits(quantize(t.z, 21u), 2u, 21u, 3u);
        }
        case 3u, 4u: {
            return zoo_morton6(o, d, t_max, 10u, salt);
        }
        default: {
            return vec2<u32>(zoo_key32(o, d, t_max, salt), 0u);
        }
    }
}
