// Dispatch helpers shared by every pass.
//
// A dispatch has at most 65,535 work groups per dimension (lavapipe and
// the WebGPU default), so a 1-D problem larger than 65,535 groups is
// dispatched as a 2-D grid of groups and linearised here. Keep in sync with
// `crates/gpu/src/kernel.rs` (`dispatch_size`).

fn linear_group(group_id: vec3<u32>, num_groups: vec3<u32>) -> u32 {
    return group_id.x + group_id.y * num_groups.x + group_id.z * num_groups.x * num_groups.y;
}
