// The uniform and the thread index shared by rle.wgsl and csd.wgsl (one
// item per thread, 256 threads per work group). RleParams mirrors
// `crates/gpu/src/passes/rle.rs` (RleParams), checked by
// `crates/gpu/tests/bindings_reflection.rs`. Needs shared/dispatch.wgsl.

const RLE_WG: u32 = 256u;

// `n`: keys (rays), or entries of the padded block arrays.
struct RleParams {
    n: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> params: RleParams;

fn rle_item(wg: vec3<u32>, nwg: vec3<u32>, li: u32) -> u32 {
    return linear_group(wg, nwg) * RLE_WG + li;
}
