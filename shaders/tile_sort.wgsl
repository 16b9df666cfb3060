// requires: shared/dispatch.wgsl shared/tile_bins.wgsl
// The `tile-sort` order (extension E8, docs/spec-extensions.md): each tile
// of 2,048 consecutive slots put in the stable counting-sort order of its
// bin `keys[s] >> 28` (16 bins: the top 4 bits of the octahedral key), in
// one work group's memory (`shared/tile_bins.wgsl`); `values[t * 2048 + i]`
// = the tile's i-th slot. One dispatch, one work group a tile, no
// synchronisation between groups. CPU twin: `rayorder_core::passes::tile_sort`.

struct TileSortParams {
    count: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> params: TileSortParams;
@group(0) @binding(1) var<storage, read> keys: array<u32>;
@group(0) @binding(2) var<storage, read_write> values: array<u32>;

const SHIFT: u32 = 28u;

@compute @workgroup_size(128)
fn sort_tiles(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let base = linear_group(wg, nwg) * TILE_SLOTS;
    if (base >= params.count) {
        return;
    }
    let first = base + li * TILE_PER_THREAD;
    tile_clear(li);
    for (var i = 0u; i < TILE_PER_THREAD; i++) {
        let s = first + i;
        if (s < params.count) {
            tile_count(keys[s] >> SHIFT, li);
        }
    }
    tile_scan(li);
    for (var i = 0u; i < TILE_PER_THREAD; i++) {
        let s = first + i;
        if (s < params.count) {
            values[base + tile_place(keys[s] >> SHIFT, li)] = s;
        }
    }
}
