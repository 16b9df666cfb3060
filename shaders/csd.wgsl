// requires: shared/dispatch.wgsl shared/rle.wgsl
// Decompression of compress-sort-decompress (paper 3.3.3). CPU twins:
// `rayorder_core::csd::csd_gather_sizes`, `csd_scatter_starts` (and the
// MARKER fill of H); host side `crates/gpu/src/passes/csd.rs`: gather
// sizes, exclusive scan -> offsets, fill H with MARKER, scatter starts,
// inclusive segmented scan (scan.wgsl) -> the ray permutation. The block
// count stays on the GPU (`count[0]`); entries past it are padding.
//
// One binding per meaning; each entry point uses the ones it names (the
// declarations are `csd::KERNELS` in csd.rs).

const CSD_MARKER: u32 = 0xffffffffu;

@group(0) @binding(1) var<storage, read> count: array<u32>;
// Sorted block indices.
@group(0) @binding(2) var<storage, read> order: array<u32>;
@group(0) @binding(3) var<storage, read> sizes: array<u32>;
@group(0) @binding(4) var<storage, read_write> sorted_sizes: array<u32>;
@group(0) @binding(5) var<storage, read> starts: array<u32>;
// The exclusive scan of sorted_sizes.
@group(0) @binding(6) var<storage, read> offsets: array<u32>;
@group(0) @binding(7) var<storage, read_write> h: array<u32>;

// sorted_sizes[i] = sizes[order[i]] for i < count, 0 for the padding up to n.
@compute @workgroup_size(256)
fn gather_sizes(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) li: u32) {
    let i = rle_item(wg, nwg, li);
    if (i >= params.n) {
        return;
    }
    var s = 0u;
    if (i < count[0]) {
        s = sizes[order[i]];
    }
    sorted_sizes[i] = s;
}

// h[i] = MARKER.
@compute @workgroup_size(256)
fn fill_marker(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) li: u32) {
    let i = rle_item(wg, nwg, li);
    if (i >= params.n) {
        return;
    }
    h[i] = CSD_MARKER;
}

// h[offsets[i]] = starts[order[i]] for i < count.
@compute @workgroup_size(256)
fn scatter_starts(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                  @builtin(local_invocation_index) li: u32) {
    let i = rle_item(wg, nwg, li);
    if (i >= params.n || i >= count[0]) {
        return;
    }
    h[offsets[i]] = starts[order[i]];
}
