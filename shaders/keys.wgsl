// requires: shared/dispatch.wgsl shared/rays.wgsl shared/keys.wgsl shared/key_hash.wgsl shared/octahedral.wgsl shared/key_zoo.wgsl
// Ray keys (spec section 7): the 32-bit key (`hash32`) and the 192-bit key
// (`hash192`, six word arrays, word 0 least significant) of every ray of a
// batch of ray records, written to the frame's slots `batch.offset + i`,
// with the slot ids `values[offset + i] = offset + i`. CPU twins:
// `rayorder_core::keys::keys_hash32`, `keys_hash192`, `keys_split32`,
// `keys_hash64`, `rayorder_core::key_zoo::keys_zoo32`, `keys_zoo64`; the key functions are `shared/key_hash.wgsl`'s. A dynamic
// order's AO rays are keyed by `hit_keys.wgsl` (no ray records); this pass
// keys the shadow rays.

@group(0) @binding(2) var<uniform> batch: KeyBatch;
@group(0) @binding(3) var<storage, read_write> rays: array<AoRay>;
@group(0) @binding(4) var<storage, read_write> keys: array<u32>;
@group(0) @binding(5) var<storage, read_write> values: array<u32>;

// Bindings 0..5: params, edges, batch, rays, keys, values.
@compute @workgroup_size(256)
fn hash32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    let r = rays[i];
    let slot = batch.offset + i;
    keys[slot] = key32(r.origin, r.dir);
    values[slot] = slot;
}

@group(0) @binding(6) var<storage, read_write> word1: array<u32>;
@group(0) @binding(7) var<storage, read_write> word2: array<u32>;
@group(0) @binding(8) var<storage, read_write> word3: array<u32>;
@group(0) @binding(9) var<storage, read_write> word4: array<u32>;
@group(0) @binding(10) var<storage, read_write> word5: array<u32>;

// Bindings 0..10: params, edges, batch, rays, word0 (the `keys` binding),
// values, word1 .. word5.
@compute @workgroup_size(256)
fn hash192(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    // The edges are bound (one layout for both entries) but unused here.
    _ = edges.cos_theta[0].x;
    let r = rays[i];
    let w = key192_words(r.origin, r.dir);
    let slot = batch.offset + i;
    keys[slot] = w[0];
    word1[slot] = w[1];
    word2[slot] = w[2];
    word3[slot] = w[3];
    word4[slot] = w[4];
    word5[slot] = w[5];
    values[slot] = slot;
}

// Bindings 0..5 and 11: params, edges (bound, unused), batch, rays, keys,
// values, dir_edges.
@compute @workgroup_size(256)
fn hash_split32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let r = rays[i];
    let slot = batch.offset + i;
    keys[slot] = key_split32(r.origin, r.dir);
    values[slot] = slot;
}

// The 64-bit key as words 0 and 1 of the 192-bit layout, words 2..5 zero
// (so the 192-bit sorts order by it). Bindings 0..6 and 11: params,
// edges (unused), batch, rays, word0, values, word1, dir_edges (256 bins).
// Words 2..5 are zeroed by the host (`clear_buffer`), which keeps the
// entry within the WebGPU default of 8 storage buffers.
@compute @workgroup_size(256)
fn hash64(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let r = rays[i];
    let w = key64_words(r.origin, r.dir);
    let slot = batch.offset + i;
    keys[slot] = w.x;
    word1[slot] = w.y;
    values[slot] = slot;
}

// Bindings 0..5: as `hash32` (edges bound, unused); the 32-bit key of
// family KEY_FAMILY (`shared/key_zoo.wgsl`, extension E7).
@compute @workgroup_size(256)
fn zoo32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let r = rays[i];
    let slot = batch.offset + i;
    keys[slot] = zoo_key32(r.origin, r.dir, r.t_max, batch.pad0);
    values[slot] = slot;
}

// Bindings 0..6: as `zoo32` and word1; the 64-bit key of family
// KEY_FAMILY as words 0 and 1 (words 2..5 zeroed by the host).
@compute @workgroup_size(256)
fn zoo64(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) li: u32) {
    let i = linear_group(wg, nwg) * 256u + li;
    if (i >= batch.count) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let r = rays[i];
    let w = zoo_key64(r.origin, r.dir, r.t_max, batch.pad0);
    let slot = batch.offset + i;
    keys[slot] = w.x;
    word1[slot] = w.y;
    values[slot] = slot;
}
