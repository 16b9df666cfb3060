// requires: shared/dispatch.wgsl shared/rle.wgsl
// Run-length encoding of keys (paper 3.3.1). CPU twins:
// `rayorder_core::rle::rle_head_flags`, `rle_emit_heads`,
// `rle_block_sizes`; host side `crates/gpu/src/passes/rle.rs`, which runs
// head_flags, the exclusive scan of the flags (block ids, block count in
// `count[0]`), emit_heads, block_sizes. The block count stays on the GPU:
// the passes dispatch over n and read count[0]. pad_blocks prepares the
// block sort of csd (`crates/gpu/src/passes/csd.rs`).
//
// One binding per meaning; each entry point uses the ones it names (the
// declarations are `rle::KERNELS` in rle.rs).

@group(0) @binding(1) var<storage, read> keys: array<u32>;
@group(0) @binding(2) var<storage, read_write> flags: array<u32>;
@group(0) @binding(3) var<storage, read> block_ids: array<u32>;
@group(0) @binding(4) var<storage, read_write> starts: array<u32>;
@group(0) @binding(5) var<storage, read_write> block_keys: array<u32>;
@group(0) @binding(6) var<storage, read> count: array<u32>;
@group(0) @binding(7) var<storage, read_write> sizes: array<u32>;
@group(0) @binding(8) var<storage, read_write> block_values: array<u32>;

// flags[i] = i == 0 || keys[i] != keys[i - 1].
@compute @workgroup_size(256)
fn head_flags(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let i = rle_item(wg, nwg, li);
    if (i >= params.n) {
        return;
    }
    var head = 1u;
    if (i > 0u) {
        head = select(0u, 1u, keys[i] != keys[i - 1u]);
    }
    flags[i] = head;
}

// For each head i (flags[i] != 0) of block b = block_ids[i]:
// starts[b] = i, block_keys[b] = keys[i].
@compute @workgroup_size(256)
fn emit_heads(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let i = rle_item(wg, nwg, li);
    if (i >= params.n) {
        return;
    }
    if (flags[i] != 0u) {
        let b = block_ids[i];
        starts[b] = i;
        block_keys[b] = keys[i];
    }
}

// sizes[b] = starts[b + 1] - starts[b] (n after the last block), for
// b < count[0].
@compute @workgroup_size(256)
fn block_sizes(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
               @builtin(local_invocation_index) li: u32) {
    let b = rle_item(wg, nwg, li);
    let blocks = count[0];
    if (b >= blocks) {
        return;
    }
    var end = params.n;
    if (b + 1u < blocks) {
        end = starts[b + 1u];
    }
    sizes[b] = end - starts[b];
}

// For the block sort over n entries: block_values[b] = b, block_keys[b] =
// MAX for b >= count[0] (they sort after every real block, the stable
// radix and the (key, value) bitonic alike).
@compute @workgroup_size(256)
fn pad_blocks(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) li: u32) {
    let b = rle_item(wg, nwg, li);
    if (b >= params.n) {
        return;
    }
    block_values[b] = b;
    if (b >= count[0]) {
        block_keys[b] = 0xffffffffu;
    }
}
