// requires: shared/dispatch.wgsl shared/rays.wgsl shared/keys.wgsl
// Ray keys (spec section 7): the 32-bit key (`hash32`) and the 192-bit key
// (`hash192`, six word arrays, word 0 least significant) of every ray of a
// batch, written to the frame's slots `batch.offset + i`, with the slot ids
// `values[offset + i] = offset + i`. CPU twins: `rayorder_core::keys::
// keys_hash32`, `keys_hash192` (the functions below mirror `translate`,
// `quantize`, `theta_bin16`, `phi_bin16`, `morton3`, `morton2`,
// `key192_components` and `collect_bits6` line by line). No division, acos
// or atan2: the bins compare with the host's f32 edge constants.

@group(0) @binding(0) var<uniform> params: KeyParams;
@group(0) @binding(1) var<uniform> edges: KeyEdges;
@group(0) @binding(2) var<uniform> batch: KeyBatch;
@group(0) @binding(3) var<storage, read_write> rays: array<AoRay>;

fn cos_theta_edge(e: u32) -> f32 { return edges.cos_theta[e >> 2u][e & 3u]; }
fn phi_cos_edge(e: u32) -> f32 { return edges.phi_cos[e >> 2u][e & 3u]; }
fn phi_sin_edge(e: u32) -> f32 { return edges.phi_sin[e >> 2u][e & 3u]; }

fn translate(o: vec3<f32>) -> vec3<f32> {
    let v = (o - params.aabb_min) * params.inv_extent;
    return min(max(v, vec3<f32>(0.0)), vec3<f32>(1.0));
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

@group(0) @binding(4) var<storage, read_write> keys: array<u32>;
@group(0) @binding(5) var<storage, read_write> values: array<u32>;

// Bindings 0..5: params, edges, batch, rays, keys, values.
@compute @workgroup_size(256)
fn hash32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    let r = rays[i];
    let slot = batch.offset + i;
    keys[slot] = key32(r.origin, r.dir);
    values[slot] = slot;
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

@group(0) @binding(6) var<storage, read_write> word1: array<u32>;
@group(0) @binding(7) var<storage, read_write> word2: array<u32>;
@group(0) @binding(8) var<storage, read_write> word3: array<u32>;
@group(0) @binding(9) var<storage, read_write> word4: array<u32>;
@group(0) @binding(10) var<storage, read_write> word5: array<u32>;

// Bindings 0..10: params, edges, batch, rays, word0 (the `keys` binding),
// values, word1 .. word5.
@compute @workgroup_size(256)
fn hash192(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    // The edges are bound (one layout for both entries) but unused here.
    _ = edges.cos_theta[0].x;
    let r = rays[i];
    let t = translate(r.origin);
    let d = r.dir;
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
    let slot = batch.offset + i;
    keys[slot] = lo.x;
    word1[slot] = lo.y;
    word2[slot] = lo.z;
    word3[slot] = hi.x;
    word4[slot] = hi.y;
    word5[slot] = hi.z;
    values[slot] = slot;
}

// ---------------------------------------------------------------------------
// Keys of other precisions (not in the spec; the key-precision study of
// `rayorder bench`). CPU twins: `rayorder_core::keys::keys_split32`
// (`KeySplit::key`) and `keys_hash64` (`key64_with`); the functions below
// mirror `theta_count`, `phi_count`, `KeySplit::key` and `key64_with` line
// by line.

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

// Bindings 0..5 and 11: params, edges (bound, unused), batch, rays, keys,
// values, dir_edges.
@compute @workgroup_size(256)
fn hash_split32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let r = rays[i];
    let slot = batch.offset + i;
    keys[slot] = key_split32(r.origin, r.dir);
    values[slot] = slot;
}

// Bit b of the 16-bit `v` moved to global bit a + 3 b of a 64-bit word
// pair (x: bits 0..32, y: bits 32..64): `part1by2_u64(v) << a`.
fn spread3_64(v: u32, a: u32) -> vec2<u32> {
    var w = vec2<u32>(0u);
    for (var b = 0u; b < 16u; b++) {
        let g = a + 3u * b;
        let bit = ((v >> b) & 1u) << (g & 31u);
        if (g < 32u) {
            w.x |= bit;
        } else {
            w.y |= bit;
        }
    }
    return w;
}

// The 64-bit key as words 0 and 1 of the 192-bit layout, words 2..5 zero
// (so the 192-bit sorts order by it). Bindings 0..11: params, edges
// (unused), batch, rays, word0, values, word1 .. word5, dir_edges (256 bins).
@compute @workgroup_size(256)
fn hash64(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let r = rays[i];
    let t = translate(r.origin);
    let origin = spread3_64(quantize(t.x, 16u), 0u) | spread3_64(quantize(t.y, 16u), 1u)
        | spread3_64(quantize(t.z, 16u), 2u);
    let dir = part1by1(phi_count(r.dir, 256u)) | (part1by1(theta_count(r.dir.z, 256u)) << 1u);
    let slot = batch.offset + i;
    keys[slot] = origin.x;
    word1[slot] = origin.y | (dir << 16u);
    word2[slot] = 0u;
    word3[slot] = 0u;
    word4[slot] = 0u;
    word5[slot] = 0u;
    values[slot] = slot;
}
