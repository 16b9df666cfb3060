// The item range of a frame pass (`crates/gpu/src/passes/frame.rs`,
// RangeUniform; its size and offsets are checked by
// `crates/gpu/tests/bindings_reflection.rs`): `count` items from `first`
// (slot, sample or sorted position; unused by passes that start at 0).
struct Range {
    first: u32,
    count: u32,
    pad0: u32,
    pad1: u32,
}
