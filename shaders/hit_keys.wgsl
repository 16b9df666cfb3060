// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/keys.wgsl shared/key_hash.wgsl shared/octahedral.wgsl shared/key_zoo.wgsl
// Keys of the AO ray slots made from the hit frame (spec section 7), the
// key pass of a dynamic order's AO rays: every slot s of batch.offset ..
// batch.offset + batch.count builds its ray in registers with `ao_ray`
// (hit s / N, sample s % N; the function `ao_ray_gen.wgsl` and the sorted
// trace use, so the same bits) and writes its key words and values[s] = s.
// One invocation per hit point, looping over the hit's slots: the hit
// point (48 bytes, three row loads) is read once for its N rays
// (llvmpipe loads a per-lane address lane by lane, so per-slot reads of
// the same point cost N times as much). No ray
// record is written or read: the keys of a whole 1024 x 1024 x 16 frame
// (4 B a slot a word) fit one binding, where its rays (537 MB) do not.
// CPU twins: `rayorder_core::passes::hit_keys_hash32`, `hit_keys_split32`,
// `hit_keys_hash64`, `hit_keys_hash192`, `hit_keys_zoo32`,
// `hit_keys_zoo64` (extension E7's families), equal to `rayorder_core::keys`'
// `keys_*` of the `ao_ray_gen` rays of the same slots; `hit_keys_leaf32`,
// `hit_keys_leaf64` (extension E11's BVH-leaf keys).
//
// The Halton table is a uniform (MAX_SPP = 4096 points as 2048 vec4 rows,
// 32 KiB) rather than a storage array: the wide entries already bind eight
// storage buffers (points, values, six key words).

@group(0) @binding(2) var<uniform> batch: KeyBatch;
@group(0) @binding(3) var<uniform> ao: AoParams;
@group(0) @binding(4) var<storage, read_write> keys: array<u32>;
@group(0) @binding(5) var<storage, read_write> values: array<u32>;
@group(0) @binding(6) var<storage, read_write> word1: array<u32>;
@group(0) @binding(7) var<storage, read_write> word2: array<u32>;
@group(0) @binding(8) var<storage, read_write> word3: array<u32>;
@group(0) @binding(9) var<storage, read_write> word4: array<u32>;
@group(0) @binding(10) var<storage, read_write> word5: array<u32>;
@group(0) @binding(12) var<uniform> halton: HaltonTable;
@group(0) @binding(13) var<storage, read> points: array<vec4<f32>>;
// The leaf entries' hit frame (extension E11): hit -> pixel, pixel ->
// primary hit, scene triangle -> leaf id in the traced layout.
@group(0) @binding(14) var<storage, read> hit_pixels: array<u32>;
@group(0) @binding(15) var<storage, read> hits: array<PrimaryHit>;
@group(0) @binding(16) var<storage, read> leaf_table: array<u32>;

// Hit point `h` from its three 16-byte rows.
fn load_point(h: u32) -> HitPoint {
    return hit_point_of_rows(points[3u * h], points[3u * h + 1u], points[3u * h + 2u]);
}

// The slots of this invocation's hit: (hit, first slot, end slot), empty
// (first >= end) past the batch.
fn hit_slots(wg: vec3<u32>, nwg: vec3<u32>, li: u32) -> vec3<u32> {
    let h = batch.offset / ao.spp + linear_group(wg, nwg) * 256u + li;
    let end = batch.offset + batch.count;
    let base = h * ao.spp;
    if (base >= end) {
        return vec3<u32>(h, 1u, 0u);
    }
    return vec3<u32>(h, max(batch.offset, base), min(end, base + ao.spp));
}

// `x` unchanged (`batch.pad0` is 0: the host writes it so), through an
// integer operation the compiler cannot see through. Without it the
// driver may fuse or reassociate the last operations of `ao_ray` with the
// first ones of the key (e.g. `(d + 1) * 0.5` of the 192-bit key), so the
// key would see other bits than a ray read from memory: lavapipe changed
// 1 in 10 192-bit keys that way. With it, the key of a ray made here has
// the bits of the key of the same ray written by `ao_ray_gen` and read by
// `keys.wgsl`.
fn opaque3(x: vec3<f32>) -> vec3<f32> {
    return bitcast<vec3<f32>>(bitcast<vec3<u32>>(x) ^ vec3<u32>(batch.pad0));
}

// The AO ray of slot `slot` of hit `h` at `point` (spec section 4), as
// stored by `ao_ray_gen`.
fn slot_ray(point: HitPoint, h: u32, slot: u32) -> AoRay {
    let k = slot - h * ao.spp;
    let row = halton.rows[k >> 1u];
    let u = select(row.xy, row.zw, (k & 1u) != 0u);
    let r = ao_ray(ao, u, point, h);
    return AoRay(opaque3(r.origin), r.t_max, opaque3(r.dir), r.hit);
}

// Bindings 0..5, 12, 13: params, edges, batch, ao, keys, values, halton, points.
@compute @workgroup_size(256)
fn hash32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let hs = hit_slots(wg, nwg, li);
    if (hs.y >= hs.z) {
        return;
    }
    let point = load_point(hs.x);
    for (var slot = hs.y; slot < hs.z; slot++) {
        let r = slot_ray(point, hs.x, slot);
        keys[slot] = key32(r.origin, r.dir);
        values[slot] = slot;
    }
}

// Bindings 0..5, 11..13: as `hash32` (edges bound, unused) and dir_edges.
@compute @workgroup_size(256)
fn hash_split32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                @builtin(local_invocation_index) li: u32) {
    let hs = hit_slots(wg, nwg, li);
    if (hs.y >= hs.z) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let point = load_point(hs.x);
    for (var slot = hs.y; slot < hs.z; slot++) {
        let r = slot_ray(point, hs.x, slot);
        keys[slot] = key_split32(r.origin, r.dir);
        values[slot] = slot;
    }
}

// Bindings 0..10, 12, 13: as `hash32` (edges bound, unused; `keys` holds
// word 0) and word1 .. word5.
@compute @workgroup_size(256)
fn hash192(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
           @builtin(local_invocation_index) li: u32) {
    let hs = hit_slots(wg, nwg, li);
    if (hs.y >= hs.z) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let point = load_point(hs.x);
    for (var slot = hs.y; slot < hs.z; slot++) {
        let r = slot_ray(point, hs.x, slot);
        let w = key192_words(r.origin, r.dir);
        keys[slot] = w[0];
        word1[slot] = w[1];
        word2[slot] = w[2];
        word3[slot] = w[3];
        word4[slot] = w[4];
        word5[slot] = w[5];
        values[slot] = slot;
    }
}

// Bindings 0..6 and 11..13: as `hash192` without words 2..5, and dir_edges
// (256 bins); the 64-bit key as words 0 and 1 of the 192-bit layout. Words
// 2..5 are zeroed by the host (`clear_buffer`), which keeps the entry
// within the WebGPU default of 8 storage buffers.
@compute @workgroup_size(256)
fn hash64(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let hs = hit_slots(wg, nwg, li);
    if (hs.y >= hs.z) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let point = load_point(hs.x);
    for (var slot = hs.y; slot < hs.z; slot++) {
        let r = slot_ray(point, hs.x, slot);
        let w = key64_words(r.origin, r.dir);
        keys[slot] = w.x;
        word1[slot] = w.y;
        values[slot] = slot;
    }
}

// Bindings 0..5, 12, 13: as `hash32` (edges bound, unused); the 32-bit
// key of family KEY_FAMILY (`shared/key_zoo.wgsl`, extension E7).
@compute @workgroup_size(256)
fn zoo32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) li: u32) {
    let hs = hit_slots(wg, nwg, li);
    if (hs.y >= hs.z) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let point = load_point(hs.x);
    for (var slot = hs.y; slot < hs.z; slot++) {
        let r = slot_ray(point, hs.x, slot);
        keys[slot] = zoo_key32(r.origin, r.dir, r.t_max, batch.pad0);
        values[slot] = slot;
    }
}

// Bindings 0..6, 12, 13: as `zoo32` and word1; the 64-bit key of family
// KEY_FAMILY as words 0 and 1 of the 192-bit layout (words 2..5 zeroed by
// the host, as for `hash64`).
@compute @workgroup_size(256)
fn zoo64(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) li: u32) {
    let hs = hit_slots(wg, nwg, li);
    if (hs.y >= hs.z) {
        return;
    }
    _ = edges.cos_theta[0].x;
    let point = load_point(hs.x);
    for (var slot = hs.y; slot < hs.z; slot++) {
        let r = slot_ray(point, hs.x, slot);
        let w = zoo_key64(r.origin, r.dir, r.t_max, batch.pad0);
        keys[slot] = w.x;
        word1[slot] = w.y;
        values[slot] = slot;
    }
}

// The leaf id of hit `h`'s triangle (`LeafInputs::leaf_of`).
fn leaf_of(h: u32) -> u32 {
    return leaf_table[hits[hit_pixels[h]].prim];
}

// The 32-bit octahedral Morton code of `d` (the `octahedral-32` key).
fn octahedral32(d: vec3<f32>) -> u32 {
    let uv = zoo_octahedral16(d);
    return part1by1(uv.x) | (part1by1(uv.y) << 1u);
}

// Bindings 0..5, 12..16: as `hash32` (params and edges bound, unused) and
// the hit frame; the 32-bit BVH-leaf key (`leaf_key32`): the id's top 24
// bits (shifted right by `leaf_shift` of the table's length) over the
// octahedral code's top 8.
@compute @workgroup_size(256)
fn leaf32(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let hs = hit_slots(wg, nwg, li);
    if (hs.y >= hs.z) {
        return;
    }
    _ = edges.cos_theta[0].x;
    _ = params.grid;
    let n = arrayLength(&leaf_table);
    let shift = select(0u, firstLeadingBit(n - 1u) + 1u - 24u, n > (1u << 24u));
    let id = leaf_of(hs.x) >> shift;
    let point = load_point(hs.x);
    for (var slot = hs.y; slot < hs.z; slot++) {
        let r = slot_ray(point, hs.x, slot);
        keys[slot] = (id << 8u) | (octahedral32(r.dir) >> 24u);
        values[slot] = slot;
    }
}

// Bindings 0..6, 12..16: as `leaf32` and word1; the 64-bit BVH-leaf key
// (`leaf_key64`) as words 0 (the octahedral code) and 1 (the leaf id) of
// the 192-bit layout (words 2..5 zeroed by the host, as for `hash64`).
@compute @workgroup_size(256)
fn leaf64(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
          @builtin(local_invocation_index) li: u32) {
    let hs = hit_slots(wg, nwg, li);
    if (hs.y >= hs.z) {
        return;
    }
    _ = edges.cos_theta[0].x;
    _ = params.grid;
    let id = leaf_of(hs.x);
    let point = load_point(hs.x);
    for (var slot = hs.y; slot < hs.z; slot++) {
        let r = slot_ray(point, hs.x, slot);
        keys[slot] = octahedral32(r.dir);
        word1[slot] = id;
        values[slot] = slot;
    }
}
