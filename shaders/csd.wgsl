// requires: shared/dispatch.wgsl
// Decompression of compress-sort-decompress (paper 3.3.3). CPU twins:
// `rayorder_core::csd::csd_gather_sizes`, `csd_scatter_starts` (and the
// MARKER fill of H); host side `crates/gpu/src/passes/csd.rs`: gather
// sizes, exclusive scan -> offsets, fill H with MARKER, scatter starts,
// inclusive segmented scan (scan.wgsl) -> the ray permutation. The block
// count stays on the GPU (`count[0]`); entries past it are padding.

const CWG: u32 = 256u;
const CSD_MARKER: u32 = 0xffffffffu;

// Keep in sync with `crates/gpu/src/passes/csd.rs` (CsdParams).
struct CsdParams {
    n: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> params: CsdParams;
@group(0) @binding(1) var<storage, read_write> b1: array<u32>;
@group(0) @binding(2) var<storage, read_write> b2: array<u32>;
@group(0) @binding(3) var<storage, read_write> b3: array<u32>;
@group(0) @binding(4) var<storage, read_write> b4: array<u32>;
@group(0) @binding(5) var<storage, read_write> b5: array<u32>;

fn item(wg: vec3<u32>, nwg: vec3<u32>, li: u32) -> u32 {
    return linear_group(wg, nwg) * CWG + li;
}

// b1 count, b2 sizes, b3 order (sorted block indices), b4 o:
// o[i] = sizes[order[i]] for i < count, 0 for the padding up to n.
@compute @workgroup_size(256)
fn gather_sizes(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) li: u32) {
    let i = item(wg, nwg, li);
    if (i >= params.n) {
        return;
    }
    var s = 0u;
    if (i < b1[0]) {
        s = b2[b3[i]];
    }
    b4[i] = s;
}

// b1 h: h[i] = MARKER.
@compute @workgroup_size(256)
fn fill_marker(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) li: u32) {
    let i = item(wg, nwg, li);
    if (i >= params.n) {
        return;
    }
    b1[i] = CSD_MARKER;
}

// b1 count, b2 starts, b3 order, b4 offsets, b5 h:
// h[offsets[i]] = starts[order[i]] for i < count.
@compute @workgroup_size(256)
fn scatter_starts(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                  @builtin(local_invocation_index) li: u32) {
    let i = item(wg, nwg, li);
    if (i >= params.n || i >= b1[0]) {
        return;
    }
    b5[b4[i]] = b2[b3[i]];
}
