// requires: shared/dispatch.wgsl shared/rays.wgsl shared/sampling.wgsl shared/keys.wgsl shared/octahedral.wgsl shared/tile_bins.wgsl
// The `coherent-gen` order (issue 13 item 2; docs/spec-extensions.md E8):
// the AO rays of each tile of 2,048 consecutive slots are made in
// registers from the hit frame (`ao_ray`, as `ao_ray_gen` and `hit_keys`
// make them) and placed in the stable counting order of their 4-bit
// direction bin, `tile-sort`'s bins, in one work group's memory:
// `values[t * 2048 + i]` = the tile's i-th slot. One dispatch from the hit
// points to the permutation: no key buffer, no origin box, no sort pass.
// CPU twin: `rayorder_core::passes::coherent_gen` (the permutation of
// `tile_sort.wgsl` over the octahedral keys of `hit_keys.wgsl:zoo32`).
//
// The counting sort is `tile_sort.wgsl`'s (`shared/tile_bins.wgsl`: thread
// `li` of 128 owns slots `16 li .. 16 li + 16` of its tile). A thread keeps its 16 bins in two words of registers (4 bits each)
// between counting and placing, rather than in a private array (indexed
// by a variable, slow on llvmpipe) or making each ray twice. The hit
// point is loaded once per hit, not per slot.

struct CoherentGenParams {
    count: u32,
    // 0 (the host writes it so): see `opaque3`.
    salt: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> params: CoherentGenParams;
@group(0) @binding(1) var<uniform> ao: AoParams;
@group(0) @binding(2) var<uniform> halton: HaltonTable;
@group(0) @binding(3) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> values: array<u32>;

fn load_point(h: u32) -> HitPoint {
    return hit_point_of_rows(points[3u * h], points[3u * h + 1u], points[3u * h + 2u]);
}

// `x` unchanged (`params.salt` is 0), through an integer operation the
// compiler cannot see through, so that the bin sees the bits `ao_ray`
// rounds to, as a ray read back from memory would (`hit_keys.wgsl`).
fn opaque3(x: vec3<f32>) -> vec3<f32> {
    return bitcast<vec3<f32>>(bitcast<vec3<u32>>(x) ^ vec3<u32>(params.salt));
}

// The direction bin of `tile-sort`: the top 4 bits of the 2-D Morton code
// of the octahedral map (`zoo_key32` of the octahedral family, >> 28),
// i.e. the top two bits of each coordinate, interleaved.
fn direction_bin(d: vec3<f32>) -> u32 {
    let uv = zoo_octahedral16(d) >> vec2<u32>(14u);
    return (uv.x & 1u) | ((uv.y & 1u) << 1u) | ((uv.x >> 1u) << 2u) | ((uv.y >> 1u) << 3u);
}

@compute @workgroup_size(128)
fn generate(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
            @builtin(local_invocation_index) li: u32) {
    let base = linear_group(wg, nwg) * TILE_SLOTS;
    if (base >= params.count) {
        return;
    }
    let first = base + li * TILE_PER_THREAD;
    tile_clear(li);
    // Bins of slots first .. first + 8 in `low`, the next 8 in `high`.
    var low = 0u;
    var high = 0u;
    var loaded = 0xffffffffu;
    var point: HitPoint;
    for (var i = 0u; i < TILE_PER_THREAD; i++) {
        let s = first + i;
        if (s < params.count) {
            // A shift and a mask for a power-of-two spp (`slot_hit_sample`).
            let hk = slot_hit_sample(s, ao.spp);
            let h = hk.x;
            let k = hk.y;
            if (h != loaded) {
                point = load_point(h);
                loaded = h;
            }
            let row = halton.rows[k >> 1u];
            let u = select(row.xy, row.zw, (k & 1u) != 0u);
            let b = direction_bin(opaque3(ao_ray(ao, u, point, h).dir));
            tile_count(b, li);
            if (i < 8u) {
                low |= b << (4u * i);
            } else {
                high |= b << (4u * (i & 7u));
            }
        }
    }
    tile_scan(li);
    for (var i = 0u; i < TILE_PER_THREAD; i++) {
        let s = first + i;
        if (s < params.count) {
            let b = (select(high, low, i < 8u) >> (4u * (i & 7u))) & 15u;
            values[base + tile_place(b, li)] = s;
        }
    }
}
