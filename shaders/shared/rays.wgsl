// Ray and hit records, mirroring `crates/core/src/layout.rs` (AoRay,
// PrimaryHit, HitPoint, SurfaceTriangle, AoParams): same fields, same
// order, 16-byte rows; sizes and offsets checked by
// `crates/gpu/tests/bindings_reflection.rs`.

// One AO ray (32 bytes). t_max == 0: a sample below the surface, which
// casts no ray and counts as occluded (spec section 4).
struct AoRay {
    origin: vec3<f32>,
    t_max: f32,
    dir: vec3<f32>,
    hit: u32,
}

// Closest hit of a primary ray (16 bytes); prim == 0xffffffff is a miss.
struct PrimaryHit {
    t: f32,
    u: f32,
    v: f32,
    prim: u32,
}

// The shading frame of a hit pixel (48 bytes).
struct HitPoint {
    position: vec3<f32>,
    pixel: u32,
    geometric_normal: vec3<f32>,
    material: u32,
    shading_normal: vec3<f32>,
    cos_view: f32,
}

// A scene triangle for the hit-point pass (96 bytes), in scene order.
struct SurfaceTriangle {
    v0: vec3<f32>,
    material: u32,
    v1: vec3<f32>,
    has_normals: u32,
    v2: vec3<f32>,
    pad0: u32,
    n0: vec3<f32>,
    pad1: u32,
    n1: vec3<f32>,
    pad2: u32,
    n2: vec3<f32>,
    pad3: u32,
}

// Per-frame AO constants (16 bytes).
struct AoParams {
    spp: u32,
    scramble: u32,
    radius: f32,
    hit_count: u32,
}

const MISS: u32 = 0xffffffffu;

// A HitPoint from its three 16-byte rows, as passes that bind the hit
// points as `array<vec4<f32>>` read them (three row loads rather than one
// load per field: llvmpipe loads a per-lane address lane by lane).
fn hit_point_of_rows(r0: vec4<f32>, r1: vec4<f32>, r2: vec4<f32>) -> HitPoint {
    return HitPoint(r0.xyz, bitcast<u32>(r0.w), r1.xyz, bitcast<u32>(r1.w), r2.xyz, r2.w);
}

// (slot / spp, slot % spp): the hit and sample of an AO ray slot. A shift
// and a mask when spp is a power of two (uniform across the dispatch):
// llvmpipe has no vector integer division and divides lane by lane.
fn slot_hit_sample(slot: u32, spp: u32) -> vec2<u32> {
    if ((spp & (spp - 1u)) == 0u) {
        return vec2<u32>(slot >> countTrailingZeros(spp), slot & (spp - 1u));
    }
    return vec2<u32>(slot / spp, slot % spp);
}
