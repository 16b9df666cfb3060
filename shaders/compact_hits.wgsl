// requires: shared/dispatch.wgsl shared/rays.wgsl shared/range.wgsl
// Compaction of the hit pixels (spec section 6: background pixels spawn no
// AO rays). CPU twin: `rayorder_core::passes::compact_hits`.
//
// Two entries around an exclusive scan (`passes::scan::ExclusiveScan`):
// - `flags`: words[p] = 1 when pixel p's primary ray hit, else 0;
// - (exclusive scan of the flags into offsets; its total is the hit count)
// - `scatter`: with words = the offsets, hit_pixels[offsets[p]] = p for hit
//   pixels (so the list is in pixel order) and hit_of_pixel[p] = offsets[p],
//   or 0xffffffff for background.
//
// Binding 2 is the flags buffer for `flags` and the offsets buffer for
// `scatter` (one variable, so that each entry's bindings run from 0).

@group(0) @binding(0) var<uniform> range: Range;
@group(0) @binding(1) var<storage, read> hits: array<PrimaryHit>;
@group(0) @binding(2) var<storage, read_write> words: array<u32>;
@group(0) @binding(3) var<storage, read_write> hit_pixels: array<u32>;
@group(0) @binding(4) var<storage, read_write> hit_of_pixel: array<u32>;

@compute @workgroup_size(256)
fn flags(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) li: u32) {
    let p = linear_group(wg, nwg) * 256u + li;
    if (p >= range.count) {
        return;
    }
    words[p] = select(0u, 1u, hits[p].prim != MISS);
}

@compute @workgroup_size(256)
fn scatter(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let p = linear_group(wg, nwg) * 256u + li;
    if (p >= range.count) {
        return;
    }
    if (hits[p].prim != MISS) {
        let o = words[p];
        hit_pixels[o] = p;
        hit_of_pixel[p] = o;
    } else {
        hit_of_pixel[p] = MISS;
    }
}
