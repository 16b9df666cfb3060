// requires: shared/dispatch.wgsl
// Prefix scans (reduce-then-scan). CPU twins: `rayorder_core::scan::
// exclusive_scan` and `inclusive_segmented_scan`; host side:
// `crates/gpu/src/passes/scan.rs` (keep TILE in sync).
//
// A tile of TILE = WG x ITEMS elements per work group; thread `li` owns the
// contiguous run `[tile * TILE + li * ITEMS, + ITEMS)` and walks it serially
// (lavapipe runs a work group's invocations as 8-wide SIMD on one CPU
// thread: serial runs are cheap, barriers are not, so there are two
// barriers per tile and lane 0 scans the WG run totals serially).
//
// `reduce` writes one total per tile; the host scans those recursively;
// `scan_tiles` then scans every tile starting from its tile's carry.
//
// Overrides: OP = 0 wrapping add, OP = 1 max. SEGMENTED = 1 (with OP = 1)
// is level 0 of the inclusive segmented scan: an element is lifted to
// `i + 1` if it is a segment start (`!= MARKER`) else 0, so the max-scan
// gives `m` = 1 + the last start at or before `i` (0: none), and the output
// is `input[m - 1] + (i + 1 - m)` (wrapping), or `i + 1` when `m = 0`; the
// serial walk of a run tracks that value directly.

override OP: u32 = 0u;
override SEGMENTED: u32 = 0u;

const WG: u32 = 128u;
const ITEMS: u32 = 32u;
const TILE: u32 = 4096u;
const SCAN_MARKER: u32 = 0xffffffffu;

// Mirrors `crates/gpu/src/passes/scan.rs` (ScanParams); size and offsets
// checked by `crates/gpu/tests/bindings_reflection.rs`.
struct ScanParams {
    // Elements at this level.
    count: u32,
    // Tiles at this level (work groups dispatched, at least).
    tiles: u32,
    // 1: start each tile from carry[tile]; 0: from the identity 0.
    has_carry: u32,
    // 1: write the grand total to total[0] (the top level, one tile).
    write_total: u32,
}

@group(0) @binding(0) var<uniform> params: ScanParams;
@group(0) @binding(1) var<storage, read_write> src: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;
@group(0) @binding(3) var<storage, read_write> carry: array<u32>;
@group(0) @binding(4) var<storage, read_write> total: array<u32>;

var<workgroup> partial: array<u32, WG>;

fn combine(a: u32, b: u32) -> u32 {
    if (OP == 1u) {
        return max(a, b);
    }
    return a + b;
}

fn lift(i: u32, x: u32) -> u32 {
    if (SEGMENTED == 1u) {
        return select(0u, i + 1u, x != SCAN_MARKER);
    }
    return x;
}

fn run_total(start: u32, end: u32) -> u32 {
    var s = 0u;
    for (var i = start; i < end; i++) {
        s = combine(s, lift(i, src[i]));
    }
    return s;
}

// Bindings 0..2: params, src, dst (dst[tile] = the tile's total).
@compute @workgroup_size(128)
fn reduce(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let tile = linear_group(wg, nwg);
    if (tile >= params.tiles) {
        return;
    }
    let start = min(tile * TILE + li * ITEMS, params.count);
    let end = min(start + ITEMS, params.count);
    partial[li] = run_total(start, end);
    workgroupBarrier();
    if (li == 0u) {
        var acc = 0u;
        for (var t = 0u; t < WG; t++) {
            acc = combine(acc, partial[t]);
        }
        dst[tile] = acc;
    }
}

// Bindings 0..4: params, src, dst, carry, total.
@compute @workgroup_size(128)
fn scan_tiles(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let tile = linear_group(wg, nwg);
    if (tile >= params.tiles) {
        return;
    }
    let start = min(tile * TILE + li * ITEMS, params.count);
    let end = min(start + ITEMS, params.count);
    partial[li] = run_total(start, end);
    workgroupBarrier();
    if (li == 0u) {
        var acc = 0u;
        if (params.has_carry != 0u) {
            acc = carry[tile];
        }
        for (var t = 0u; t < WG; t++) {
            let v = partial[t];
            partial[t] = acc;
            acc = combine(acc, v);
        }
        if (params.write_total != 0u) {
            total[0] = acc;
        }
    }
    workgroupBarrier();
    let before = partial[li];
    if (SEGMENTED == 1u) {
        // Inclusive segmented scan: the value of element start - 1.
        var prev = start;
        if (before != 0u) {
            prev = src[before - 1u] + (start - before);
        }
        for (var i = start; i < end; i++) {
            let x = src[i];
            prev = select(prev + 1u, x, x != SCAN_MARKER);
            dst[i] = prev;
        }
    } else {
        var running = before;
        for (var i = start; i < end; i++) {
            let x = src[i];
            dst[i] = running;
            running = combine(running, x);
        }
    }
}
