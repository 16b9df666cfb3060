// requires: shared/dispatch.wgsl
// Stable LSD radix sort of (u32 key, u32 value) pairs, one 8-bit digit per
// pass: `upsweep` (per-tile digit histograms, digit-major), an exclusive
// scan of the histograms (scan.wgsl), `downsweep` (stable scatter). CPU
// twin: `rayorder_core::sort::radix_sort_pairs32` (same permutation); host
// side `crates/gpu/src/passes/radix.rs`.
//
// Lavapipe cost model: a work group runs on one CPU thread as 8-wide SIMD,
// barriers and scattered writes are slow, serial loops per lane are cheap.
// So a work group is WG = 8 lanes (one SIMD row) and lane `l` owns the
// contiguous run of RUN items `[tile * TILE + l * RUN, + RUN)`; ranking is
// stable without per-item barriers: per-lane digit counts `cnt[d * WG + l]`
// in workgroup memory, turned into per-lane scatter offsets by one scan in
// (digit, lane) order, then every lane walks its run in order again.
// Two barriers per tile.

override RUN: u32 = 512u;
const WG: u32 = 8u;

// Keep in sync with `crates/gpu/src/passes/radix.rs` (RadixParams).
struct RadixParams {
    n: u32,
    shift: u32,
    tiles: u32,
    pad: u32,
}

@group(0) @binding(0) var<uniform> params: RadixParams;
@group(0) @binding(1) var<storage, read_write> keys_in: array<u32>;
// upsweep: hist; downsweep: values in.
@group(0) @binding(2) var<storage, read_write> buf2: array<u32>;
@group(0) @binding(3) var<storage, read_write> offsets: array<u32>;
@group(0) @binding(4) var<storage, read_write> keys_out: array<u32>;
@group(0) @binding(5) var<storage, read_write> values_out: array<u32>;

var<workgroup> cnt: array<u32, 2048>; // 256 * WG

fn count_run(l: u32, start: u32, end: u32) {
    for (var d = 0u; d < 256u; d++) {
        cnt[d * WG + l] = 0u;
    }
    let shift = params.shift;
    for (var i = start; i < end; i++) {
        let c = ((keys_in[i] >> shift) & 0xffu) * WG + l;
        cnt[c] = cnt[c] + 1u;
    }
}

// Bindings 0..2: params, keys, hist (hist[d * tiles + tile]).
@compute @workgroup_size(8)
fn upsweep(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) l: u32) {
    let tile = linear_group(wg, nwg);
    if (tile >= params.tiles) {
        return;
    }
    let start = min((tile * WG + l) * RUN, params.n);
    let end = min(start + RUN, params.n);
    count_run(l, start, end);
    workgroupBarrier();
    for (var d = l; d < 256u; d += WG) {
        var s = 0u;
        for (var k = 0u; k < WG; k++) {
            s += cnt[d * WG + k];
        }
        buf2[d * params.tiles + tile] = s;
    }
}

// Bindings 0..5: params, keys in, values in, offsets (the exclusive scan
// of the histograms), keys out, values out.
@compute @workgroup_size(8)
fn downsweep(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
             @builtin(local_invocation_index) l: u32) {
    let tile = linear_group(wg, nwg);
    if (tile >= params.tiles) {
        return;
    }
    let start = min((tile * WG + l) * RUN, params.n);
    let end = min(start + RUN, params.n);
    count_run(l, start, end);
    workgroupBarrier();
    for (var d = l; d < 256u; d += WG) {
        var running = offsets[d * params.tiles + tile];
        for (var k = 0u; k < WG; k++) {
            let c = cnt[d * WG + k];
            cnt[d * WG + k] = running;
            running += c;
        }
    }
    workgroupBarrier();
    let shift = params.shift;
    for (var i = start; i < end; i++) {
        let key = keys_in[i];
        let c = ((key >> shift) & 0xffu) * WG + l;
        let pos = cnt[c];
        cnt[c] = pos + 1u;
        keys_out[pos] = key;
        values_out[pos] = buf2[i];
    }
}

// Bindings 0..3: params (n), source, indices, destination:
// dst[i] = src[idx[i]] (the 192-bit sort's word gather; also the final
// gather of the values).
@compute @workgroup_size(256)
fn gather(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= params.n) {
        return;
    }
    offsets[i] = keys_in[buf2[i]];
}

// Bindings 0..1: params (n), dst: dst[i] = i.
@compute @workgroup_size(256)
fn iota(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= params.n) {
        return;
    }
    keys_in[i] = i;
}
