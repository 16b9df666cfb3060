// The stable counting sort of one tile of 2,048 slots by a 4-bit bin in
// one work group's memory (extension E8), shared by `tile_sort.wgsl` (bins
// from the key buffer) and `coherent_gen.wgsl` (bins of rays made in
// registers). CPU twin: `rayorder_core::passes::tile_sort`.
//
// Thread `li` of 128 owns slots `16 li .. 16 li + 16` of its tile and the
// counters `tile_counts[b * 128 + li]` of every bin b, so the counting
// needs no atomics and the order is stable: a bin's slots come thread by
// thread, and within a thread in slot order. The counters (8 KiB) and the
// partial sums fit the WebGPU default of 16 KiB of work-group memory.
// Call `tile_clear`, `tile_count` for each owned slot, `tile_scan` (in
// uniform control flow: it holds the barriers), then `tile_place` for
// each owned slot in slot order.

const TILE_THREADS: u32 = 128u;
const TILE_PER_THREAD: u32 = 16u;
const TILE_SLOTS: u32 = 2048u;
const TILE_BINS: u32 = 16u;

// tile_counts[b * TILE_THREADS + t]: bin-major, so the exclusive scan of
// the array in index order gives each (bin, thread) its first position.
var<workgroup> tile_counts: array<u32, 2048>;
var<workgroup> tile_sums: array<u32, 128>;

fn tile_clear(li: u32) {
    for (var b = 0u; b < TILE_BINS; b++) {
        tile_counts[b * TILE_THREADS + li] = 0u;
    }
}

fn tile_count(b: u32, li: u32) {
    tile_counts[b * TILE_THREADS + li] += 1u;
}

// The exclusive scan of tile_counts: each thread sums 16 entries, a
// Hillis-Steele scan of the 128 sums, then each writes its 16 offsets.
fn tile_scan(li: u32) {
    workgroupBarrier();
    var own = 0u;
    for (var j = 0u; j < TILE_PER_THREAD; j++) {
        own += tile_counts[li * TILE_PER_THREAD + j];
    }
    tile_sums[li] = own;
    workgroupBarrier();
    for (var step = 1u; step < TILE_THREADS; step <<= 1u) {
        var add = 0u;
        if (li >= step) {
            add = tile_sums[li - step];
        }
        workgroupBarrier();
        tile_sums[li] += add;
        workgroupBarrier();
    }
    var run = tile_sums[li] - own;
    for (var j = 0u; j < TILE_PER_THREAD; j++) {
        let c = tile_counts[li * TILE_PER_THREAD + j];
        tile_counts[li * TILE_PER_THREAD + j] = run;
        run += c;
    }
    workgroupBarrier();
}

// The position within the tile of thread li's next slot of bin b.
fn tile_place(b: u32, li: u32) -> u32 {
    let at = tile_counts[b * TILE_THREADS + li];
    tile_counts[b * TILE_THREADS + li] = at + 1u;
    return at;
}
