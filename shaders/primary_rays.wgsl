// requires: shared/dispatch.wgsl shared/rays.wgsl
// Primary ray generation (spec section 2). CPU twin:
// `rayorder_core::passes::primary_rays`.
//
// One ray per pixel of the tile through its centre: rays[p] for the tile's
// pixel p = ty * tile_width + tx, frame pixel (x, y) = (tile_x + tx,
// tile_y + ty), t_max = inf (written as the bit pattern 0x7f800000) and
// hit = y * width + x, the frame pixel index (extension E6: a tile's
// pixels keep their frame coordinates; hit_points hands the index on to
// the sampling of section 4).

// Mirrors `crates/gpu/src/passes/primary.rs` (CameraUniform); size and
// offsets checked by `crates/gpu/tests/bindings_reflection.rs`.
struct CameraUniform {
    eye: vec3<f32>,
    width: u32,
    forward: vec3<f32>,
    height: u32,
    right: vec3<f32>,
    tan_half_fov: f32,
    up: vec3<f32>,
    aspect: f32,
    tile_x: u32,
    tile_y: u32,
    tile_width: u32,
    tile_height: u32,
}

@group(0) @binding(0) var<uniform> camera: CameraUniform;
@group(0) @binding(1) var<storage, read_write> rays: array<AoRay>;

@compute @workgroup_size(256)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) li: u32) {
    let p = linear_group(wg, nwg) * 256u + li;
    let count = camera.tile_width * camera.tile_height;
    if (p >= count) {
        return;
    }
    let x = camera.tile_x + p % camera.tile_width;
    let y = camera.tile_y + p / camera.tile_width;
    let sx = ((f32(x) + 0.5) / f32(camera.width) * 2.0 - 1.0) * camera.tan_half_fov * camera.aspect;
    let sy = (1.0 - (f32(y) + 0.5) / f32(camera.height) * 2.0) * camera.tan_half_fov;
    // Written out as the CPU twin computes it (glam: v * (1 / sqrt(dot(v, v))),
    // products summed left to right) rather than with `normalize`, whose
    // lowering may use an approximate reciprocal square root: the same
    // bits on both sides keep silhouette pixels from flipping (spec 5a).
    let v = camera.forward + sx * camera.right + sy * camera.up;
    let len2 = v.x * v.x + v.y * v.y + v.z * v.z;
    let dir = v * (1.0 / sqrt(len2));
    rays[p] = AoRay(camera.eye, bitcast<f32>(0x7f800000u), dir, y * camera.width + x);
}
