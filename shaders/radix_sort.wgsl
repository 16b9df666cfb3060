// requires: shared/dispatch.wgsl
// Stable LSD radix sort of (u32 key, u32 value) pairs, 8-bit digits,
// reduce-then-scan (no work group ever waits for another). CPU twin:
// `rayorder_core::sort::radix_sort_pairs32` (same permutation); host side
// `crates/gpu/src/passes/radix.rs`, whose module docs give the design and
// the measurements behind it.
//
// Per sort: `varying_bits` ORs every key and every key's complement (one
// read of the keys), `plan` turns that into the digits that vary (a digit
// with one non-empty bucket is the same byte in every key: its pass would
// be the identity) and writes the indirect dispatch arguments of the
// digit passes. Per digit pass ("slot" s < plan.passes, digit
// plan.shifts[s]): `upsweep` (per-tile digit histograms, digit-major, and
// per-item ranks), an exclusive scan of the histograms (scan.wgsl),
// `downsweep` (stable scatter). The slots ping-pong between the caller's
// pair (A) and a scratch pair (B); `copy_back` (dispatched only when an
// odd number of passes ran) moves the result from B to A.
//
// Lavapipe cost model: a work group runs on one CPU thread as 8-wide SIMD,
// barriers and scattered writes are slow, serial loops per lane are cheap.
// So a work group is WG = 8 lanes (one SIMD row) and lane `l` owns the
// contiguous run of RUN items `[tile * TILE + l * RUN, + RUN)`; ranking is
// stable without per-item barriers: the upsweep counts per-lane digits
// `cnt[d * WG + l]` in workgroup memory (keys read as vec4s), stores each
// item's rank within its (lane, digit) and the per-lane counts; the
// downsweep turns the counts and the scanned tile offsets into per-lane
// starts (one barrier) and places every item at start + rank. Nothing
// depends on the subgroup width: no subgroup operation is used, and the
// only cross-lane communication goes through workgroup memory and
// `workgroupBarrier`.
//
// Bindings stay within the WebGPU defaults: at most 7 storage buffers per
// entry point, 8 KiB of workgroup memory, 256 invocations.

override RUN: u32 = 4096u; // a multiple of 8, < 65536: lane counts and ranks hold 16-bit counts
const WG: u32 = 8u;

// Mirrors `crates/gpu/src/passes/radix.rs` (RadixParams); size and offsets
// checked by `crates/gpu/tests/bindings_reflection.rs`.
struct RadixParams {
    n: u32,
    // The digit pass (0..4) this dispatch is; its shift is plan.shifts[slot].
    slot: u32,
    tiles: u32,
    // 1: the lane counts do not fit one binding (tiny runs): the upsweep
    // does not store them and the downsweep recounts its run.
    recount: u32,
    // Where the lane counts start in `counts` (in vec4s; the ranks come
    // first).
    lanecnt_base: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// Indirect dispatch arguments (x, y, z work groups).
struct DispatchArgs {
    x: u32,
    y: u32,
    z: u32,
}

// Mirrors `RadixPlan` in `crates/gpu/src/passes/radix.rs`. Written by
// `varying_bits` (the two ORs, cleared by the host first) and `plan`.
struct RadixPlan {
    // OR of every key, and of every key's complement: the bits that vary
    // are or_keys & or_not_keys.
    or_keys: u32,
    or_not_keys: u32,
    // Digit passes that run (0..=4) and their shifts, least significant
    // first.
    passes: u32,
    varying_mask: u32,
    shifts: array<u32, 4>,
    // The upsweep and downsweep dispatch of each slot: the tiles when the
    // slot runs, 0 work groups when it does not.
    sweep: array<DispatchArgs, 4>,
    // `copy_back`'s dispatch: its work groups when `passes` is odd, else 0.
    copy: DispatchArgs,
}

// The same plan with atomic ORs, for `varying_bits` and `plan`.
struct RadixPlanAtomic {
    or_keys: atomic<u32>,
    or_not_keys: atomic<u32>,
    passes: u32,
    varying_mask: u32,
    shifts: array<u32, 4>,
    sweep: array<DispatchArgs, 4>,
    copy: DispatchArgs,
}

@group(0) @binding(0) var<uniform> params: RadixParams;
// The pass's input pair as vec4s (one 16-byte load per lane per 4 items;
// the host makes both buffers hold whole vec4s past `n`, so the last,
// partial vec4 is read from the buffer itself).
@group(0) @binding(1) var<storage, read> keys_in4: array<vec4<u32>>;
@group(0) @binding(2) var<storage, read> values_in4: array<vec4<u32>>;
// Binding 3 is the upsweep's per-tile digit histograms (hist[d * tiles +
// tile]) and, after the scan, the downsweep's offsets: two names, one per
// entry point.
@group(0) @binding(3) var<storage, read_write> hist: array<u32>;
@group(0) @binding(3) var<storage, read> offsets: array<u32>;
@group(0) @binding(4) var<storage, read_write> keys_out: array<u32>;
@group(0) @binding(5) var<storage, read_write> values_out: array<u32>;
// The ranks, then the lane counts. Ranks: each item's rank among the items
// of its digit in its lane's run (from the upsweep's counting), 16 bits
// each, one vec4 per 8 items (item 8j + 2h + s in bits 16s.. of
// counts[j][h]): the downsweep places item i at its lane's start for the
// digit + its rank without a read-modify-write of `cnt` per item. Lane
// counts: per tile and digit, the 8 lanes' counts, 16 bits each (RUN <
// 65536): counts[lanecnt_base + tile * 256 + d] = lanes (0|1, 2|3, 4|5,
// 6|7); the downsweep turns them into starts without recounting.
@group(0) @binding(6) var<storage, read_write> counts: array<vec4<u32>>;
@group(0) @binding(7) var<storage, read> plan_in: RadixPlan;
@group(0) @binding(7) var<storage, read_write> plan_rw: RadixPlanAtomic;

var<workgroup> cnt: array<u32, 2048>; // 256 * WG

fn key_at(i: u32) -> u32 {
    return keys_in4[i >> 2u][i & 3u];
}

fn value_at(i: u32) -> u32 {
    return values_in4[i >> 2u][i & 3u];
}

// Counts `key`'s digit in lane l's column; returns the count before.
fn bump(key: u32, shift: u32, l: u32) -> u32 {
    let c = ((key >> shift) & 0xffu) * WG + l;
    let r = cnt[c];
    cnt[c] = r + 1u;
    return r;
}

// Zeroes lane l's column of `cnt` and counts the digits of its run there,
// storing each item's rank (16 bits, two per word, eight per vec4). RUN is
// a multiple of 8 (the host rounds it), so a run starts on a whole rank
// vec4 and only the run holding `n`'s partial group of 8 has a tail, which
// no other lane touches.
fn count_run(tile: u32, l: u32, shift: u32) {
    for (var d = 0u; d < 256u; d++) {
        cnt[d * WG + l] = 0u;
    }
    let start = min((tile * WG + l) * RUN, params.n);
    let end = min(start + RUN, params.n);
    let b = max(end & ~7u, start);
    for (var j = start >> 3u; j < (b >> 3u); j++) {
        let k0 = keys_in4[2u * j];
        let k1 = keys_in4[2u * j + 1u];
        let r0 = bump(k0.x, shift, l);
        let r1 = bump(k0.y, shift, l);
        let r2 = bump(k0.z, shift, l);
        let r3 = bump(k0.w, shift, l);
        let r4 = bump(k1.x, shift, l);
        let r5 = bump(k1.y, shift, l);
        let r6 = bump(k1.z, shift, l);
        let r7 = bump(k1.w, shift, l);
        counts[j] = vec4<u32>(r0 | (r1 << 16u), r2 | (r3 << 16u), r4 | (r5 << 16u), r6 | (r7 << 16u));
    }
    if (b < end) {
        var packed = vec4<u32>(0u);
        for (var i = b; i < end; i++) {
            let s = i - b;
            packed[s >> 1u] |= bump(key_at(i), shift, l) << (16u * (s & 1u));
        }
        counts[b >> 3u] = packed;
    }
}

// Bindings 0, 1, 3, 6, 7: params, keys (vec4s), hist, counts, plan.
@compute @workgroup_size(8)
fn upsweep(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) l: u32) {
    let tile = linear_group(wg, nwg);
    if (tile >= params.tiles || params.slot >= plan_in.passes) {
        return;
    }
    count_run(tile, l, plan_in.shifts[params.slot]);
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
        counts[params.lanecnt_base + tile * 256u + d] =
            vec4<u32>(c0 | (c1 << 16u), c2 | (c3 << 16u), c4 | (c5 << 16u), c6 | (c7 << 16u));
    }
}

fn place(key: u32, value: u32, rank: u32, shift: u32, l: u32) {
    let pos = cnt[((key >> shift) & 0xffu) * WG + l] + rank;
    keys_out[pos] = key;
    values_out[pos] = value;
}

// Bindings 0..7: params, keys and values in (vec4s), offsets (the
// exclusive scan of the histograms), keys out, values out, counts, plan.
@compute @workgroup_size(8)
fn downsweep(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
             @builtin(local_invocation_index) l: u32) {
    let tile = linear_group(wg, nwg);
    if (tile >= params.tiles || params.slot >= plan_in.passes) {
        return;
    }
    let shift = plan_in.shifts[params.slot];
    if (params.recount != 0u) {
        count_run(tile, l, shift);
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
        let p = counts[params.lanecnt_base + tile * 256u + d];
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
    let start = min((tile * WG + l) * RUN, params.n);
    let end = min(start + RUN, params.n);
    let b = max(end & ~7u, start);
    for (var j = start >> 3u; j < (b >> 3u); j++) {
        let k0 = keys_in4[2u * j];
        let k1 = keys_in4[2u * j + 1u];
        let v0 = values_in4[2u * j];
        let v1 = values_in4[2u * j + 1u];
        let r = counts[j];
        place(k0.x, v0.x, r.x & 0xffffu, shift, l);
        place(k0.y, v0.y, r.x >> 16u, shift, l);
        place(k0.z, v0.z, r.y & 0xffffu, shift, l);
        place(k0.w, v0.w, r.y >> 16u, shift, l);
        place(k1.x, v1.x, r.z & 0xffffu, shift, l);
        place(k1.y, v1.y, r.z >> 16u, shift, l);
        place(k1.z, v1.z, r.w & 0xffffu, shift, l);
        place(k1.w, v1.w, r.w >> 16u, shift, l);
    }
    if (b < end) {
        let r = counts[b >> 3u];
        for (var i = b; i < end; i++) {
            let s = i - b;
            place(key_at(i), value_at(i), (r[s >> 1u] >> (16u * (s & 1u))) & 0xffffu, shift, l);
        }
    }
}

const VARYING_WG: u32 = 256u;
var<workgroup> wg_or: atomic<u32>;
var<workgroup> wg_or_not: atomic<u32>;

// Bindings 0, 1, 7: params, keys (vec4s), plan (its two ORs cleared by
// the host). Thread t of the dispatch's G threads ORs the vec4s t, t + G,
// ...; the components of the last vec4 past `n` are left out.
@compute @workgroup_size(256)
fn varying_bits(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) li: u32) {
    if (li == 0u) {
        atomicStore(&wg_or, 0u);
        atomicStore(&wg_or_not, 0u);
    }
    workgroupBarrier();
    let threads = nwg.x * nwg.y * VARYING_WG;
    let whole = params.n >> 2u;
    var acc = vec4<u32>(0u);
    var acc_not = vec4<u32>(0u);
    for (var j = linear_group(wg, nwg) * VARYING_WG + li; j < whole; j += threads) {
        let k = keys_in4[j];
        acc |= k;
        acc_not |= ~k;
    }
    var o = acc.x | acc.y | acc.z | acc.w;
    var on = acc_not.x | acc_not.y | acc_not.z | acc_not.w;
    if (linear_group(wg, nwg) == 0u && li == 0u) {
        for (var i = whole * 4u; i < params.n; i++) {
            let k = key_at(i);
            o |= k;
            on |= ~k;
        }
    }
    atomicOr(&wg_or, o);
    atomicOr(&wg_or_not, on);
    workgroupBarrier();
    if (li == 0u) {
        atomicOr(&plan_rw.or_keys, atomicLoad(&wg_or));
        atomicOr(&plan_rw.or_not_keys, atomicLoad(&wg_or_not));
    }
}

// `groups` work groups as the 2-D grid of `dispatch_size` in
// `crates/gpu/src/kernel.rs` (x <= 65,535, x * y >= groups).
fn grid(groups: u32) -> DispatchArgs {
    if (groups <= 65535u) {
        return DispatchArgs(groups, 1u, 1u);
    }
    let y = (groups + 65534u) / 65535u;
    return DispatchArgs((groups + y - 1u) / y, y, 1u);
}

// Bindings 0, 7: params, plan. One invocation: the digits that vary, in
// order, and the dispatches of the slots and of `copy_back`.
@compute @workgroup_size(1)
fn plan() {
    let mask = atomicLoad(&plan_rw.or_keys) & atomicLoad(&plan_rw.or_not_keys);
    var passes = 0u;
    for (var d = 0u; d < 4u; d++) {
        if (((mask >> (8u * d)) & 0xffu) != 0u) {
            plan_rw.shifts[passes] = 8u * d;
            passes += 1u;
        }
    }
    for (var s = passes; s < 4u; s++) {
        plan_rw.shifts[s] = 0u;
    }
    plan_rw.passes = passes;
    plan_rw.varying_mask = mask;
    for (var s = 0u; s < 4u; s++) {
        if (s < passes) {
            plan_rw.sweep[s] = grid(params.tiles);
        } else {
            plan_rw.sweep[s] = DispatchArgs(0u, 1u, 1u);
        }
    }
    if ((passes & 1u) == 1u) {
        plan_rw.copy = grid((params.n + 1023u) / 1024u);
    } else {
        plan_rw.copy = DispatchArgs(0u, 1u, 1u);
    }
}

// The result of an odd number of passes, from the scratch pair (bindings
// 1, 2) back to the caller's (bindings 4, 5, as vec4s), one vec4 per
// thread; the last vec4 keeps the caller's components past `n`.
@group(0) @binding(4) var<storage, read_write> keys_back4: array<vec4<u32>>;
@group(0) @binding(5) var<storage, read_write> values_back4: array<vec4<u32>>;

@compute @workgroup_size(256)
fn copy_back(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
             @builtin(local_invocation_index) li: u32) {
    let j = linear_group(wg, nwg) * 256u + li;
    if (4u * j >= params.n) {
        return;
    }
    if (4u * j + 3u < params.n) {
        keys_back4[j] = keys_in4[j];
        values_back4[j] = values_in4[j];
        return;
    }
    var k = keys_back4[j];
    var v = values_back4[j];
    let sk = keys_in4[j];
    let sv = values_in4[j];
    for (var c = 0u; 4u * j + c < params.n; c++) {
        k[c] = sk[c];
        v[c] = sv[c];
    }
    keys_back4[j] = k;
    values_back4[j] = v;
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
