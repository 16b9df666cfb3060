// Sampling and the AO ray frame (spec sections 3 and 4). Mirrors
// `crates/core/src/sampling.rs` operation for operation (same operand
// order, same constants as exact hex literals), and `ao_ray` mirrors
// `rayorder_core::passes::ao_ray`. Passes that call `ao_ray` must also
// require `shared/rays.wgsl` (AoParams, HitPoint, AoRay), listed before
// this file.
//
// The Halton points are not computed here: the host computes them exactly
// (`rayorder_core::sampling::halton_table`) and uploads the table, so CPU
// and GPU use the same bits.

// 2^-32 exactly.
const INV_2_32: f32 = 0x1p-32f;
// 2 * pi as f32 (= 2 * f32(pi), exactly, as the CPU computes it).
const TWO_PI: f32 = 0x1.921fb6p2f;
// Wächter-Binder constants: origin 1/32, float scale 1/65536, int scale 256.
const OFFSET_ORIGIN: f32 = 0.03125;
const OFFSET_FLOAT_SCALE: f32 = 1.52587890625e-05;
const OFFSET_INT_SCALE: f32 = 256.0;

// O'Neill's PCG-RXS-M-XS output function (`sampling::pcg_hash`).
fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// `x - floor(x)` (`sampling::fract`), written out rather than WGSL's
// `fract`, whose implementation a driver may choose.
fn fract_exact(x: f32) -> f32 {
    return x - floor(x);
}

// Cranley-Patterson shift of a pixel (`sampling::cp_shift`): u32 -> f32
// (round to nearest even, OpConvertUToF), then times 2^-32 (exact).
fn cp_shift(pixel: u32) -> vec2<f32> {
    let a = pcg_hash(pixel);
    let b = pcg_hash(a);
    return vec2<f32>(f32(a) * INV_2_32, f32(b) * INV_2_32);
}

// The sample point (`sampling::sample_point`).
fn sample_point(halton: vec2<f32>, pixel: u32, scramble: bool) -> vec2<f32> {
    if (scramble) {
        let s = cp_shift(pixel);
        return vec2<f32>(fract_exact(halton.x + s.x), fract_exact(halton.y + s.y));
    }
    return halton;
}

// Cosine-weighted hemisphere (`sampling::cosine_hemisphere`).
fn cosine_hemisphere(u: vec2<f32>) -> vec3<f32> {
    let r = sqrt(u.x);
    let phi = TWO_PI * u.y;
    return vec3<f32>(r * cos(phi), r * sin(phi), sqrt(max(1.0 - u.x, 0.0)));
}

// Duff et al. 2017 branchless ONB (`sampling::onb_duff`); `sign` follows
// the sign bit of n.z, so -0 picks -1.
struct Onb {
    b1: vec3<f32>,
    b2: vec3<f32>,
}

fn onb_duff(n: vec3<f32>) -> Onb {
    let sign = select(1.0, -1.0, (bitcast<u32>(n.z) & 0x80000000u) != 0u);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let b1 = vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let b2 = vec3<f32>(b, sign + n.y * n.y * a, -n.y);
    return Onb(b1, b2);
}

// `x b1 + y b2 + z n`, not renormalised (`sampling::to_world`).
fn to_world(local: vec3<f32>, b1: vec3<f32>, b2: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return local.x * b1 + local.y * b2 + local.z * n;
}

fn offset_component(p: f32, n: f32) -> f32 {
    // i32(f32) truncates toward zero, as the listing's int() does.
    let of_i = i32(OFFSET_INT_SCALE * n);
    let bits = bitcast<i32>(p);
    let p_i = bitcast<f32>(select(bits + of_i, bits - of_i, p < 0.0));
    if (abs(p) < OFFSET_ORIGIN) {
        return p + OFFSET_FLOAT_SCALE * n;
    }
    return p_i;
}

// Wächter-Binder origin offset (`sampling::offset_ray_origin`).
fn offset_ray_origin(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(offset_component(p.x, n.x), offset_component(p.y, n.y), offset_component(p.z, n.z));
}

// The AO ray of one sample (`passes::ao_ray`): cosine direction in the
// Duff frame around ns, origin offset along ng, interval (0, R]; a
// direction with dot(d, ng) <= 0 casts no ray (t_max = 0).
fn ao_ray(params: AoParams, halton: vec2<f32>, point: HitPoint, hit: u32) -> AoRay {
    let ns = point.shading_normal;
    let ng = point.geometric_normal;
    let onb = onb_duff(ns);
    let u = sample_point(halton, point.pixel, params.scramble != 0u);
    let dir = to_world(cosine_hemisphere(u), onb.b1, onb.b2, ns);
    let origin = offset_ray_origin(point.position, ng);
    let t_max = select(0.0, params.radius, dot(dir, ng) > 0.0);
    return AoRay(origin, t_max, dir, hit);
}
