// Ray key parameters (spec section 7), mirroring `crates/core/src/keys.rs`
// (KeyParams) and `crates/gpu/src/passes/keys.rs` (KeyEdges, filled on the
// host from core::keys' f32 constants so that both sides use the same
// bits; KeyBatch); sizes and offsets checked by
// `crates/gpu/tests/bindings_reflection.rs`.

// The ray AABB's minimum and the host-computed reciprocal of its extent (0
// for an axis of zero or non-finite extent); the origin grid (0: the box's
// even grid, spec section 7; 1: the quantile grid of extension E10, whose
// table maps each axis's box coordinate first: entry i = a * 1025 + b at
// grid_table[i >> 2][i & 3], core::origin_grid::OriginGridTable).
struct KeyParams {
    aabb_min: vec3<f32>,
    grid: u32,
    inv_extent: vec3<f32>,
    pad1: u32,
    grid_table: array<vec4<u32>, 769>,
}

// The direction bin edges, index e = i - 1 for edge i = 1..=15, stored as
// component e & 3 of row e >> 2 (16-byte rows; entry 15 unused):
// cos_theta = cos(pi i / 16) (core::keys::COS_THETA_EDGES), phi_cos/phi_sin
// = cos/sin(-pi + 2 pi i / 16) (PHI_EDGE_COS, PHI_EDGE_SIN).
struct KeyEdges {
    cos_theta: array<vec4<f32>, 4>,
    phi_cos: array<vec4<f32>, 4>,
    phi_sin: array<vec4<f32>, 4>,
}

// One batch of a key pass: `count` rays, written to the frame's key slots
// `offset ..`.
struct KeyBatch {
    count: u32,
    offset: u32,
    pad0: u32,
    pad1: u32,
}

// The Halton table of `hit_keys.wgsl` as a uniform (`crates/gpu/src/passes/
// keys.rs`, HaltonUniform): point k at row k >> 1, `xy` for even k and `zw`
// for odd k; MAX_SPP = 4096 points.
struct HaltonTable {
    rows: array<vec4<f32>, 2048>,
}
