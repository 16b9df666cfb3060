// The direction's octant and its octahedral map in 16-bit fixed point
// (extension E7's `octant` and `octahedral` families), with no globals:
// shared by `key_zoo.wgsl` and `coherent_gen.wgsl`. CPU twins:
// `rayorder_core::key_zoo::octant`, `octahedral16`. Integer and exactly
// rounded f32 operations only, so both sides give the same bits.

fn zoo_sign_bit(x: f32) -> u32 {
    return bitcast<u32>(x) >> 31u;
}

fn zoo_octant(d: vec3<f32>) -> u32 {
    return zoo_sign_bit(d.x) | (zoo_sign_bit(d.y) << 1u) | (zoo_sign_bit(d.z) << 2u);
}

// The octahedral map in 16-bit fixed point and integer division.
fn zoo_octahedral16(d: vec3<f32>) -> vec2<u32> {
    let x = u32(abs(d.x) * 65536.0);
    let y = u32(abs(d.y) * 65536.0);
    let z = u32(abs(d.z) * 65536.0);
    let s = x + y + z;
    if (s == 0u) {
        return vec2<u32>(0u);
    }
    let a = (x << 15u) / s;
    let b = (y << 15u) / s;
    var uv = vec2<u32>(a, b);
    if (zoo_sign_bit(d.z) != 0u) {
        uv = vec2<u32>(32768u - b, 32768u - a);
    }
    let u = select(min(32768u + uv.x, 65535u), 32768u - uv.x, zoo_sign_bit(d.x) == 1u);
    let v = select(min(32768u + uv.y, 65535u), 32768u - uv.y, zoo_sign_bit(d.y) == 1u);
    return vec2<u32>(u, v);
}
