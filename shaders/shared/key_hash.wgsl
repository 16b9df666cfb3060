// Needs shared/keys.wgsl (KeyParams, KeyEdges) before it in the requires line.
// The key functions of the key passes (spec section 7), shared by
// `keys.wgsl` (keys of ray records) and `hit_keys.wgsl` (keys of rays made
// in registers from the hit frame), so that both compute the same bits.
// CPU twins in `rayorder_core::keys`: the functions below mirror
// `translate` (and `translate_box`; `grid_map` mirrors
// `rayorder_core::origin_grid::OriginGridTable::map`), `quantize`, `theta_bin16`, `phi_bin16`, `morton3`,
// `morton2`, `key192_components`, `collect_bits6`, `theta_count`,
// `phi_count`, `KeySplit::key` and `key64_with` line by line. No division,
// acos or atan2: the bins compare with the host's f32 edge constants.
//
// Bindings every key entry shares: 0 params, 1 edges, 11 dir_edges (the
// entries of the configurable bins only).

@group(0) @binding(0) var<uniform> params: KeyParams;
@group(0) @binding(1) var<uniform> edges: KeyEdges;

fn cos_theta_edge(e: u32) -> f32 { return edges.cos_theta[e >> 2u][e & 3u]; }
fn phi_cos_edge(e: u32) -> f32 { return edges.phi_cos[e >> 2u][e & 3u]; }
fn phi_sin_edge(e: u32) -> f32 { return edges.phi_sin[e >> 2u][e & 3u]; }

// The origin's place in the box (spec section 7), whatever the grid.
fn translate_box(o: vec3<f32>) -> vec3<f32> {
    let v = (o - params.aabb_min) * params.inv_extent;
    return min(max(v, vec3<f32>(0.0)), vec3<f32>(1.0));
}

// Entry b (0..=1024) of axis a's quantile-grid table.
fn grid_entry(a: u32, b: u32) -> u32 {
    let i = a * 1025u + b;
    return params.grid_table[i >> 2u][i & 3u];
}

// The quantile grid's map of axis a (core::origin_grid::OriginGridTable::map):
// the box coordinate at 20 bits, its bin's table entries, linear inside
// the bin, in integers; v * 2^-22 is exact.
fn grid_map(a: u32, t: f32) -> f32 {
    let q = min(u32(max(t * 1048576.0, 0.0)), 1048575u);
    let b = q >> 10u;
    let lo = grid_entry(a, b);
    let hi = grid_entry(a, b + 1u);
    return f32(lo + (((hi - lo) * (q & 1023u)) >> 10u)) * (1.0 / 4194304.0);
}

// The origin grid the pipeline keys on (a pipeline constant): 0 the box's
// even grid (spec section 7), 1 the quantile grid (extension E10), whose
// table params.grid_table holds. A constant, not a branch on params.grid:
// the box-grid pipelines then carry no grid code at all (on lavapipe the
// run-time branch alone made a 300-frame run's resident memory grow by
// 35 MiB, against 5 without it; crates/gpu/tests/long_run.rs).
override ORIGIN_GRID: u32 = 0u;

// The coordinate a key quantizes: the box coordinate, through the quantile
// grid's table in the ORIGIN_GRID = 1 pipelines (extension E10).
fn translate(o: vec3<f32>) -> vec3<f32> {
    let t = translate_box(o);
    if (ORIGIN_GRID == 0u) {
        return t;
    }
    return vec3<f32>(grid_map(0u, t.x), grid_map(1u, t.y), grid_map(2u, t.z));
}

// min(2^bits - 1, floor(t * 2^bits)), t >= 0.
fn quantize(t: f32, bits: u32) -> u32 {
    let scale = f32(1u << bits);
    return min(u32(max(t * scale, 0.0)), (1u << bits) - 1u);
}

fn theta_bin16(d: vec3<f32>) -> u32 {
    var n = 0u;
    for (var e = 0u; e < 15u; e++) {
        n += select(0u, 1u, d.z <= cos_theta_edge(e));
    }
    return n;
}

// cross_j >= 0 for edge j (1-based).
fn cross_nonneg(d: vec3<f32>, j: u32) -> u32 {
    return select(0u, 1u, (d.y * phi_cos_edge(j - 1u) - d.x * phi_sin_edge(j - 1u)) >= 0.0);
}

fn phi_bin16(d: vec3<f32>) -> u32 {
    let x = d.x;
    let y = d.y;
    if (y > 0.0) {
        var n = 8u;
        for (var j = 9u; j < 16u; j++) {
            n += cross_nonneg(d, j);
        }
        return n;
    } else if (y < 0.0) {
        var n = 0u;
        for (var j = 1u; j < 8u; j++) {
            n += cross_nonneg(d, j);
        }
        return n;
    } else if (x > 0.0 || (x == 0.0 && (bitcast<u32>(x) >> 31u) == 0u)) {
        return 8u;
    } else if ((bitcast<u32>(y) >> 31u) != 0u) {
        return 0u;
    }
    return 15u;
}

fn part1by2(v: u32) -> u32 {
    var x = v & 0x3ffu;
    x = (x | (x << 16u)) & 0x030000ffu;
    x = (x | (x << 8u)) & 0x0300f00fu;
    x = (x | (x << 4u)) & 0x030c30c3u;
    x = (x | (x << 2u)) & 0x09249249u;
    return x;
}

fn part1by1(v: u32) -> u32 {
    var x = v & 0xffffu;
    x = (x | (x << 8u)) & 0x00ff00ffu;
    x = (x | (x << 4u)) & 0x0f0f0f0fu;
    x = (x | (x << 2u)) & 0x33333333u;
    x = (x | (x << 1u)) & 0x55555555u;
    return x;
}

fn key32(o: vec3<f32>, d: vec3<f32>) -> u32 {
    let t = translate(o);
    let origin = part1by2(quantize(t.x, 8u)) | (part1by2(quantize(t.y, 8u)) << 1u)
        | (part1by2(quantize(t.z, 8u)) << 2u);
    let dir = part1by1(phi_bin16(d)) | (part1by1(theta_bin16(d)) << 1u);
    return origin | (dir << 24u);
}

// The 192-bit key's words: bit b of component c lands at global bit c + 6 b.
// Bits 0..16 of every component fill words 0..3 and bits 16..32 words 3..6
// at the same in-word positions (6 * 16 = 96 = 3 words).
fn spread16(v: u32, k: u32) -> vec3<u32> {
    var w = vec3<u32>(0u);
    for (var b = 0u; b < 16u; b++) {
        let g = k + 6u * b;
        let bit = ((v >> b) & 1u) << (g & 31u);
        let word = g >> 5u;
        if (word == 0u) {
            w.x |= bit;
        } else if (word == 1u) {
            w.y |= bit;
        } else {
            w.z |= bit;
        }
    }
    return w;
}

// The six words of the 192-bit key of (o, d), word 0 least significant.
fn key192_words(o: vec3<f32>, d: vec3<f32>) -> array<u32, 6> {
    let t = translate(o);
    let c0 = quantize(t.x, 24u);
    let c1 = quantize(t.y, 24u);
    let c2 = quantize(t.z, 24u);
    let c3 = quantize((d.x + 1.0) * 0.5, 21u);
    let c4 = quantize((d.y + 1.0) * 0.5, 21u);
    let c5 = quantize((d.z + 1.0) * 0.5, 21u);
    let m = 0xffffu;
    let lo = spread16(c0 & m, 0u) | spread16(c1 & m, 1u) | spread16(c2 & m, 2u) | spread16(c3 & m, 3u)
        | spread16(c4 & m, 4u) | spread16(c5 & m, 5u);
    let hi = spread16(c0 >> 16u, 0u) | spread16(c1 >> 16u, 1u) | spread16(c2 >> 16u, 2u) | spread16(c3 >> 16u, 3u)
        | spread16(c4 >> 16u, 4u) | spread16(c5 >> 16u, 5u);
    return array<u32, 6>(lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
}

// ---------------------------------------------------------------------------
// Keys of other precisions (not in the spec; the key-precision study of
// `rayorder bench`). CPU twins: `rayorder_core::keys::KeySplit::key` and
// `key64_with`.

// Bits per origin axis and per direction angle of `hash_split32`
// (`hash64` uses 16 and 8). Pipeline constants: one pipeline per split.
override ORIGIN_BITS: u32 = 8u;
override DIR_BITS: u32 = 4u;

// The edges of `2^DIR_BITS` bins per angle (`rayorder_core::keys::DirBins`),
// B - 1 of each: cos_theta at [0, B-1), phi_cos at [B-1, 2(B-1)), phi_sin
// at [2(B-1), 3(B-1)). A storage buffer: 256 bins need 765 floats.
@group(0) @binding(11) var<storage, read> dir_edges: array<f32>;

// The number of edges cos(pi i / B) >= z.
fn theta_count(z: f32, bins: u32) -> u32 {
    var n = 0u;
    for (var e = 0u; e + 1u < bins; e++) {
        n += select(0u, 1u, z <= dir_edges[e]);
    }
    return n;
}

// cross_j >= 0 for edge j (1-based) of B bins.
fn cross_nonneg_b(d: vec3<f32>, j: u32, bins: u32) -> u32 {
    let c = dir_edges[(bins - 1u) + j - 1u];
    let s = dir_edges[2u * (bins - 1u) + j - 1u];
    return select(0u, 1u, (d.y * c - d.x * s) >= 0.0);
}

fn phi_count(d: vec3<f32>, bins: u32) -> u32 {
    if (bins == 1u) {
        return 0u;
    }
    let half = bins / 2u;
    let x = d.x;
    let y = d.y;
    if (y > 0.0) {
        var n = half;
        for (var j = half + 1u; j < bins; j++) {
            n += cross_nonneg_b(d, j, bins);
        }
        return n;
    } else if (y < 0.0) {
        var n = 0u;
        for (var j = 1u; j < half; j++) {
            n += cross_nonneg_b(d, j, bins);
        }
        return n;
    } else if (x > 0.0 || (x == 0.0 && (bitcast<u32>(x) >> 31u) == 0u)) {
        return half;
    } else if ((bitcast<u32>(y) >> 31u) != 0u) {
        return 0u;
    }
    return bins - 1u;
}

fn key_split32(o: vec3<f32>, d: vec3<f32>) -> u32 {
    let t = translate(o);
    let ob = ORIGIN_BITS;
    let origin = part1by2(quantize(t.x, ob)) | (part1by2(quantize(t.y, ob)) << 1u) | (part1by2(quantize(t.z, ob)) << 2u);
    if (DIR_BITS == 0u) {
        return origin;
    }
    let bins = 1u << DIR_BITS;
    let dir = part1by1(phi_count(d, bins)) | (part1by1(theta_count(d.z, bins)) << 1u);
    return origin | (dir << (3u * ob));
}

// Bit b < bits of v moved to global bit c + stride b of a 64-bit word
// pair (x: bits 0..32, y: bits 32..64): component c of a Morton code of
// `stride` components (CPU twin: `rayorder_core::key_zoo::spread`).
fn spread_bits(v: u32, c: u32, bits: u32, stride: u32) -> vec2<u32> {
    var w = vec2<u32>(0u);
    for (var b = 0u; b < bits; b++) {
        let g = c + stride * b;
        let bit = ((v >> b) & 1u) << (g & 31u);
        if (g < 32u) {
            w.x |= bit;
        } else {
            w.y |= bit;
        }
    }
    return w;
}

// Bit b of the 16-bit `v` moved to global bit a + 3 b of a 64-bit word
// pair: `part1by2_u64(v) << a`.
fn spread3_64(v: u32, a: u32) -> vec2<u32> {
    return spread_bits(v, a, 16u, 3u);
}

// The 64-bit key of (o, d) as (low word, high word): 16 bits per origin
// axis, 256 bins per angle (`dir_edges` of 256 bins).
fn key64_words(o: vec3<f32>, d: vec3<f32>) -> vec2<u32> {
    let t = translate(o);
    let origin = spread3_64(quantize(t.x, 16u), 0u) | spread3_64(quantize(t.y, 16u), 1u)
        | spread3_64(quantize(t.z, 16u), 2u);
    let dir = part1by1(phi_count(d, 256u)) | (part1by1(theta_count(d.z, 256u)) << 1u);
    return vec2<u32>(origin.x, origin.y | (dir << 16u));
}
