// requires: shared/dispatch.wgsl
// Run-length encoding of keys (paper 3.3.1). CPU twins:
// `rayorder_core::rle::rle_head_flags`, `rle_emit_heads`,
// `rle_block_sizes`; host side `crates/gpu/src/passes/rle.rs`, which runs
// head_flags, the exclusive scan of the flags (block ids, block count in
// `count[0]`), emit_heads, block_sizes. The block count stays on the GPU:
// the passes dispatch over n and read count[0].
//
// The bindings are generic `u32` arrays; each entry names its use.

const RWG: u32 = 256u;

// Keep in sync with `crates/gpu/src/passes/rle.rs` (RleParams).
struct RleParams {
    n: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> params: RleParams;
@group(0) @binding(1) var<storage, read_write> b1: array<u32>;
@group(0) @binding(2) var<storage, read_write> b2: array<u32>;
@group(0) @binding(3) var<storage, read_write> b3: array<u32>;
@group(0) @binding(4) var<storage, read_write> b4: array<u32>;
@group(0) @binding(5) var<storage, read_write> b5: array<u32>;

fn item(wg: vec3<u32>, nwg: vec3<u32>, li: u32) -> u32 {
    return linear_group(wg, nwg) * RWG + li;
}

// b1 keys, b2 flags: flags[i] = i == 0 || keys[i] != keys[i - 1].
@compute @workgroup_size(256)
fn head_flags(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let i = item(wg, nwg, li);
    if (i >= params.n) {
        return;
    }
    var head = 1u;
    if (i > 0u) {
        head = select(0u, 1u, b1[i] != b1[i - 1u]);
    }
    b2[i] = head;
}

// b1 keys, b2 flags, b3 block ids, b4 starts, b5 block keys.
@compute @workgroup_size(256)
fn emit_heads(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let i = item(wg, nwg, li);
    if (i >= params.n) {
        return;
    }
    if (b2[i] != 0u) {
        let b = b3[i];
        b4[b] = i;
        b5[b] = b1[i];
    }
}

// b1 starts, b2 count, b3 sizes: sizes[b] = starts[b + 1] - starts[b]
// (n after the last block), for b < count[0].
@compute @workgroup_size(256)
fn block_sizes(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) li: u32) {
    let b = item(wg, nwg, li);
    let count = b2[0];
    if (b >= count) {
        return;
    }
    var end = params.n;
    if (b + 1u < count) {
        end = b1[b + 1u];
    }
    b3[b] = end - b1[b];
}

// b1 count, b2 block keys, b3 block values: for the block sort over n
// entries, values[b] = b, keys[b] = MAX for b >= count[0] (they sort after
// every real block, the stable radix and the (key, value) bitonic alike).
@compute @workgroup_size(256)
fn pad_blocks(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let b = item(wg, nwg, li);
    if (b >= params.n) {
        return;
    }
    b3[b] = b;
    if (b >= b1[0]) {
        b2[b] = 0xffffffffu;
    }
}
