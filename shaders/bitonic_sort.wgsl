// requires: shared/dispatch.wgsl
// Bitonic sort of (key, value) pairs compared lexicographically, on m
// elements (a power of two, at least LT), padded beyond n with (MAX, MAX).
// CPU twin: `rayorder_core::sort::bitonic_sort_pairs32` /
// `bitonic_sort_pairs192` (step (k, j) = `bitonic_step`); host side
// `crates/gpu/src/passes/bitonic.rs`.
//
// 32-bit keys: `local32` runs every step with j < LT inside a work group's
// tile of LT elements in workgroup memory (all k <= LT at the start; the
// j < LT tail of each larger k), `step32` one global (k, j) step with
// j >= LT. 192-bit keys (six word buffers, word 5 most significant):
// `step192`, one dispatch per step.

const LT: u32 = 2048u;
const BWG: u32 = 256u;
const KMAX: u32 = 0xffffffffu;

// Mirrors `crates/gpu/src/passes/bitonic.rs` (BitonicParams); size and
// offsets checked by `crates/gpu/tests/bindings_reflection.rs`.
struct BitonicParams {
    // Real elements (fill: the first padded index).
    n: u32,
    // Elements (a power of two).
    m: u32,
    // step: k; local: the first k.
    k: u32,
    // step: j; local: the last k.
    j: u32,
}

@group(0) @binding(0) var<uniform> params: BitonicParams;
@group(0) @binding(1) var<storage, read_write> keys: array<u32>;
@group(0) @binding(2) var<storage, read_write> values: array<u32>;

var<workgroup> skeys: array<u32, LT>;
var<workgroup> svals: array<u32, LT>;

// (ka, va) > (kb, vb)
fn greater(ka: u32, va: u32, kb: u32, vb: u32) -> bool {
    return ka > kb || (ka == kb && va > vb);
}

// The pair index p of step j: elements i (bit j clear) and i + j.
fn pair_lo(p: u32, j: u32) -> u32 {
    return ((p & ~(j - 1u)) << 1u) | (p & (j - 1u));
}

// Bindings 0..2: params, keys, values: (MAX, MAX) at [n, m).
@compute @workgroup_size(256)
fn fill32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = params.n + linear_group(wg, nwg) * BWG + li;
    if (i >= params.m) {
        return;
    }
    keys[i] = KMAX;
    values[i] = KMAX;
}

@compute @workgroup_size(256)
fn step32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let p = linear_group(wg, nwg) * BWG + li;
    let j = params.j;
    if (p >= params.m / 2u) {
        return;
    }
    let i = pair_lo(p, j);
    let l = i + j;
    let ka = keys[i];
    let va = values[i];
    let kb = keys[l];
    let vb = values[l];
    let ascending = (i & params.k) == 0u;
    if (greater(ka, va, kb, vb) == ascending) {
        keys[i] = kb;
        values[i] = vb;
        keys[l] = ka;
        values[l] = va;
    }
}

// Steps k = params.k ..= params.j (doubling), j = min(k / 2, LT / 2) .. 1,
// on the work group's tile.
@compute @workgroup_size(256)
fn local32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let tile = linear_group(wg, nwg);
    let base = tile * LT;
    if (base >= params.m) {
        return;
    }
    for (var q = 0u; q < LT / BWG; q++) {
        let t = q * BWG + li;
        skeys[t] = keys[base + t];
        svals[t] = values[base + t];
    }
    workgroupBarrier();
    for (var k = params.k; k <= params.j; k <<= 1u) {
        for (var j = min(k >> 1u, LT >> 1u); j > 0u; j >>= 1u) {
            for (var q = 0u; q < LT / (2u * BWG); q++) {
                let i = pair_lo(q * BWG + li, j);
                let l = i + j;
                let ka = skeys[i];
                let va = svals[i];
                let kb = skeys[l];
                let vb = svals[l];
                if (greater(ka, va, kb, vb) == (((base + i) & k) == 0u)) {
                    skeys[i] = kb;
                    svals[i] = vb;
                    skeys[l] = ka;
                    svals[l] = va;
                }
            }
            workgroupBarrier();
        }
    }
    for (var q = 0u; q < LT / BWG; q++) {
        let t = q * BWG + li;
        keys[base + t] = skeys[t];
        values[base + t] = svals[t];
    }
}

@group(0) @binding(3) var<storage, read_write> word1: array<u32>;
@group(0) @binding(4) var<storage, read_write> word2: array<u32>;
@group(0) @binding(5) var<storage, read_write> word3: array<u32>;
@group(0) @binding(6) var<storage, read_write> word4: array<u32>;
@group(0) @binding(7) var<storage, read_write> word5: array<u32>;

// Bindings 0..7: params, word0 (`keys`), values, word1 .. word5.
@compute @workgroup_size(256)
fn fill192(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let i = params.n + linear_group(wg, nwg) * BWG + li;
    if (i >= params.m) {
        return;
    }
    keys[i] = KMAX;
    values[i] = KMAX;
    word1[i] = KMAX;
    word2[i] = KMAX;
    word3[i] = KMAX;
    word4[i] = KMAX;
    word5[i] = KMAX;
}

fn load192(i: u32) -> array<u32, 7> {
    return array<u32, 7>(values[i], keys[i], word1[i], word2[i], word3[i], word4[i], word5[i]);
}

fn store192(i: u32, e: array<u32, 7>) {
    values[i] = e[0];
    keys[i] = e[1];
    word1[i] = e[2];
    word2[i] = e[3];
    word3[i] = e[4];
    word4[i] = e[5];
    word5[i] = e[6];
}

// a > b comparing word 5 .. word 0, then the value.
fn greater192(a: array<u32, 7>, b: array<u32, 7>) -> bool {
    if (a[6] != b[6]) { return a[6] > b[6]; }
    if (a[5] != b[5]) { return a[5] > b[5]; }
    if (a[4] != b[4]) { return a[4] > b[4]; }
    if (a[3] != b[3]) { return a[3] > b[3]; }
    if (a[2] != b[2]) { return a[2] > b[2]; }
    if (a[1] != b[1]) { return a[1] > b[1]; }
    return a[0] > b[0];
}

@compute @workgroup_size(256)
fn step192(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let p = linear_group(wg, nwg) * BWG + li;
    let j = params.j;
    if (p >= params.m / 2u) {
        return;
    }
    let i = pair_lo(p, j);
    let l = i + j;
    let a = load192(i);
    let b = load192(l);
    if (greater192(a, b) == ((i & params.k) == 0u)) {
        store192(i, b);
        store192(l, a);
    }
}
