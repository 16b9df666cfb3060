// requires: shared/dispatch.wgsl
// The `tile-sort` order (extension E8, docs/spec-extensions.md): each tile
// of 2,048 consecutive slots put in the stable counting-sort order of its
// bin `keys[s] >> 28` (16 bins: the top 4 bits of the octahedral key), in
// one work group's memory; `values[t * 2048 + i]` = the tile's i-th slot.
// One dispatch, one work group a tile, no synchronisation between groups.
// CPU twin: `rayorder_core::passes::tile_sort`.
//
// Thread `li` of 128 owns slots `16 li .. 16 li + 16` of its tile and the
// counters `counts[b * 128 + li]` of every bin b, so the counting needs no
// atomics and the order is stable: a bin's slots come thread by thread,
// and within a thread in slot order. The counters (8 KiB) and the partial
// sums fit the WebGPU default of 16 KiB of work-group memory.

struct TileSortParams {
    count: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> params: TileSortParams;
@group(0) @binding(1) var<storage, read> keys: array<u32>;
@group(0) @binding(2) var<storage, read_write> values: array<u32>;

const THREADS: u32 = 128u;
const PER_THREAD: u32 = 16u;
const TILE: u32 = 2048u;
const BINS: u32 = 16u;
const SHIFT: u32 = 28u;

// counts[b * THREADS + t]: bin-major, so the exclusive scan of the array
// in index order gives each (bin, thread) its first output position.
var<workgroup> counts: array<u32, 2048>;
var<workgroup> sums: array<u32, 128>;

@compute @workgroup_size(128)
fn sort_tiles(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let base = linear_group(wg, nwg) * TILE;
    if (base >= params.count) {
        return;
    }
    let first = base + li * PER_THREAD;
    for (var b = 0u; b < BINS; b++) {
        counts[b * THREADS + li] = 0u;
    }
    for (var i = 0u; i < PER_THREAD; i++) {
        let s = first + i;
        if (s < params.count) {
            let b = keys[s] >> SHIFT;
            counts[b * THREADS + li] += 1u;
        }
    }
    workgroupBarrier();
    // The exclusive scan of counts: each thread sums 16 entries, a
    // Hillis-Steele scan of the 128 sums, then each writes its 16 offsets.
    var own = 0u;
    for (var j = 0u; j < PER_THREAD; j++) {
        own += counts[li * PER_THREAD + j];
    }
    sums[li] = own;
    workgroupBarrier();
    for (var step = 1u; step < THREADS; step <<= 1u) {
        var add = 0u;
        if (li >= step) {
            add = sums[li - step];
        }
        workgroupBarrier();
        sums[li] += add;
        workgroupBarrier();
    }
    var run = sums[li] - own;
    for (var j = 0u; j < PER_THREAD; j++) {
        let c = counts[li * PER_THREAD + j];
        counts[li * PER_THREAD + j] = run;
        run += c;
    }
    workgroupBarrier();
    for (var i = 0u; i < PER_THREAD; i++) {
        let s = first + i;
        if (s < params.count) {
            let b = keys[s] >> SHIFT;
            let at = counts[b * THREADS + li];
            counts[b * THREADS + li] = at + 1u;
            values[base + at] = s;
        }
    }
}
