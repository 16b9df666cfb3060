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
// stable without per-item barriers: the upsweep counts per-lane digits
// `cnt[d * WG + l]` in workgroup memory (keys read as vec4s), stores each
// item's rank within its (lane, digit) and the per-lane counts; the
// downsweep turns the counts and the scanned tile offsets into per-lane
// starts (one barrier) and places every item at start + rank.

override RUN: u32 = 4096u; // a multiple of 4, < 65536: lanecnt and ranks hold 16-bit counts
const WG: u32 = 8u;

// Mirrors `crates/gpu/src/passes/radix.rs` (RadixParams); size and offsets
// checked by `crates/gpu/tests/bindings_reflection.rs`.
struct RadixParams {
    n: u32,
    shift: u32,
    tiles: u32,
    // 1: the lane counts do not fit one binding (tiny runs): the upsweep
    // does not store them and the downsweep recounts its run.
    recount: u32,
}

@group(0) @binding(0) var<uniform> params: RadixParams;
@group(0) @binding(1) var<storage, read_write> keys_in: array<u32>;
// Binding 2 is the upsweep's per-tile digit histograms and the
// downsweep's input values: two names, one per entry point (each entry's
// bindings are declared in `crates/gpu/src/passes/radix.rs`).
@group(0) @binding(2) var<storage, read_write> hist: array<u32>;
@group(0) @binding(2) var<storage, read_write> values_in: array<u32>;
// The exclusive scan of the histograms.
@group(0) @binding(3) var<storage, read_write> offsets: array<u32>;
@group(0) @binding(4) var<storage, read_write> keys_out: array<u32>;
@group(0) @binding(5) var<storage, read_write> values_out: array<u32>;
// The same buffers as bindings 1 and 2 seen as vec4s (one 16-byte load per
// lane instead of four scattered 4-byte loads); the scalar views serve the
// unaligned head and tail of a run.
@group(0) @binding(6) var<storage, read_write> keys_in4: array<vec4<u32>>;
@group(0) @binding(7) var<storage, read_write> values_in4: array<vec4<u32>>;
// Per-tile per-lane digit counts from the upsweep, two lanes per u32
// (16 bits each; RUN < 65536): lanecnt[tile * 256 + d] = lanes (0|1, 2|3,
// 4|5, 6|7). The downsweep turns them into offsets without recounting.
@group(0) @binding(8) var<storage, read_write> lanecnt: array<vec4<u32>>;

// Each item's rank among the items of its digit in its lane's run (from
// the upsweep's counting), 16 bits each (RUN < 65536), one vec2 per 4
// items (item 4j + 2h + s in bits 16s.. of ranks[j][h]): the downsweep
// places item i at cnt[digit * WG + l] (its lane's start for the digit) +
// its rank without a read-modify-write of `cnt` per item. 16 bits halve
// the ranks' traffic against whole words.
@group(0) @binding(9) var<storage, read_write> ranks: array<vec2<u32>>;

var<workgroup> cnt: array<u32, 2048>; // 256 * WG

// Counts `key`'s digit in lane l's column; returns the count before.
fn bump(key: u32, shift: u32, l: u32) -> u32 {
    let c = ((key >> shift) & 0xffu) * WG + l;
    let r = cnt[c];
    cnt[c] = r + 1u;
    return r;
}

// Zeroes lane l's column of `cnt` and counts the digits of its run there,
// storing each item's rank (16 bits, two per word). RUN is a multiple of 4
// (the host rounds it), so a run starts on a whole vec4 and only the run
// holding `n`'s partial vec4 has a tail, which no other lane touches.
fn count_run(tile: u32, l: u32) {
    for (var d = 0u; d < 256u; d++) {
        cnt[d * WG + l] = 0u;
    }
    let shift = params.shift;
    let start = min((tile * WG + l) * RUN, params.n);
    let end = min(start + RUN, params.n);
    let b = max(end & ~3u, start);
    for (var j = start >> 2u; j < (b >> 2u); j++) {
        let k = keys_in4[j];
        let r0 = bump(k.x, shift, l);
        let r1 = bump(k.y, shift, l);
        let r2 = bump(k.z, shift, l);
        let r3 = bump(k.w, shift, l);
        ranks[j] = vec2<u32>(r0 | (r1 << 16u), r2 | (r3 << 16u));
    }
    if (b < end) {
        var lo = bump(keys_in[b], shift, l);
        var hi = 0u;
        if (b + 1u < end) {
            lo |= bump(keys_in[b + 1u], shift, l) << 16u;
        }
        if (b + 2u < end) {
            hi = bump(keys_in[b + 2u], shift, l);
        }
        ranks[b >> 2u] = vec2<u32>(lo, hi);
    }
}

// Bindings 0, 1, 2, 6, 8: params, keys (scalar and vec4 views), hist
// (hist[d * tiles + tile]), lanecnt.
@compute @workgroup_size(8)
fn upsweep(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) l: u32) {
    let tile = linear_group(wg, nwg);
    if (tile >= params.tiles) {
        return;
    }
    count_run(tile, l);
    workgroupBarrier();
    for (var d = l; d < 256u; d += WG) {
        let c0 = cnt[d * WG];
        let c1 = cnt[d * WG + 1u];
        let c2 = cnt[d * WG + 2u];
        let c3 = cnt[d * WG + 3u];
        let c4 = cnt[d * WG + 4u];
        let c5 = cnt[d * WG + 5u];
        let c6 = cnt[d * WG + 6u];
        let c7 = cnt[d * WG + 7u];
        hist[d * params.tiles + tile] = c0 + c1 + c2 + c3 + c4 + c5 + c6 + c7;
        if (params.recount != 0u) {
            continue;
        }
        lanecnt[tile * 256u + d] = vec4<u32>(c0 | (c1 << 16u), c2 | (c3 << 16u), c4 | (c5 << 16u), c6 | (c7 << 16u));
    }
}

fn place(key: u32, value: u32, rank: u32, shift: u32, l: u32) {
    let pos = cnt[((key >> shift) & 0xffu) * WG + l] + rank;
    keys_out[pos] = key;
    values_out[pos] = value;
}

// Bindings 0..8: params, keys in, values in, offsets (the exclusive scan
// of the histograms), keys out, values out, keys in and values in as
// vec4s, lanecnt.
@compute @workgroup_size(8)
fn downsweep(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
             @builtin(local_invocation_index) l: u32) {
    let tile = linear_group(wg, nwg);
    if (tile >= params.tiles) {
        return;
    }
    if (params.recount != 0u) {
        count_run(tile, l);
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
    }
    for (var d = l; d < 256u; d += WG) {
        if (params.recount != 0u) {
            break;
        }
        var running = offsets[d * params.tiles + tile];
        let p = lanecnt[tile * 256u + d];
        cnt[d * WG] = running;
        running += p.x & 0xffffu;
        cnt[d * WG + 1u] = running;
        running += p.x >> 16u;
        cnt[d * WG + 2u] = running;
        running += p.y & 0xffffu;
        cnt[d * WG + 3u] = running;
        running += p.y >> 16u;
        cnt[d * WG + 4u] = running;
        running += p.z & 0xffffu;
        cnt[d * WG + 5u] = running;
        running += p.z >> 16u;
        cnt[d * WG + 6u] = running;
        running += p.w & 0xffffu;
        cnt[d * WG + 7u] = running;
    }
    workgroupBarrier();
    let shift = params.shift;
    let start = min((tile * WG + l) * RUN, params.n);
    let end = min(start + RUN, params.n);
    let b = max(end & ~3u, start);
    for (var j = start >> 2u; j < (b >> 2u); j++) {
        let k = keys_in4[j];
        let v = values_in4[j];
        let r = ranks[j];
        place(k.x, v.x, r.x & 0xffffu, shift, l);
        place(k.y, v.y, r.x >> 16u, shift, l);
        place(k.z, v.z, r.y & 0xffffu, shift, l);
        place(k.w, v.w, r.y >> 16u, shift, l);
    }
    if (b < end) {
        let r = ranks[b >> 2u];
        place(keys_in[b], values_in[b], r.x & 0xffffu, shift, l);
        if (b + 1u < end) {
            place(keys_in[b + 1u], values_in[b + 1u], r.x >> 16u, shift, l);
        }
        if (b + 2u < end) {
            place(keys_in[b + 2u], values_in[b + 2u], r.y & 0xffffu, shift, l);
        }
    }
}

// gather_dst[i] = gather_src[gather_idx[i]] (the 192-bit sort's word
// gather; also the final gather of the values), at bindings 1..3 beside
// the sweeps' own.
@group(0) @binding(1) var<storage, read_write> gather_src: array<u32>;
@group(0) @binding(2) var<storage, read_write> gather_idx: array<u32>;
@group(0) @binding(3) var<storage, read_write> gather_dst: array<u32>;

@compute @workgroup_size(256)
fn gather(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= params.n) {
        return;
    }
    gather_dst[i] = gather_src[gather_idx[i]];
}

// iota_dst[i] = i.
@group(0) @binding(1) var<storage, read_write> iota_dst: array<u32>;

@compute @workgroup_size(256)
fn iota(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= params.n) {
        return;
    }
    iota_dst[i] = i;
}
