//! One module per pass (or family of passes sharing a WGSL file).

pub mod bitonic;
pub mod coherent_gen;
pub mod csd;
pub mod effects;
pub mod frame;
pub mod hit_keys;
pub mod keys;
pub mod origin_histogram;
pub mod primary;
pub mod radix;
pub mod reorder;
pub mod rle;
pub mod scan;
pub mod tile_sort;
pub mod trace;

use crate::bindings::KernelDecl;

/// The buffers of a 32-bit pair sort ([`radix::RadixSort::sort_pairs32`],
/// [`bitonic::BitonicSort::sort_pairs32`]), by binding name: sorted in place.
pub struct SortPairs32<'a> {
    /// `keys`: one `u32` key per pair.
    pub keys: &'a wgpu::Buffer,
    /// `values`: one `u32` value per pair.
    pub values: &'a wgpu::Buffer,
}

/// The buffers of a 192-bit pair sort ([`radix::RadixSort::sort_pairs192`],
/// [`bitonic::BitonicSort::sort_pairs192`]), by binding name.
pub struct SortPairs192<'a> {
    /// `keys`, `word1` .. `word5`: the six key words, word 0 least
    /// significant, one `u32` per pair each.
    pub words: [&'a wgpu::Buffer; 6],
    /// `values`: one `u32` value per pair, sorted in place.
    pub values: &'a wgpu::Buffer,
}

/// Every kernel declaration of every pass module (the reflection test
/// requires each WGSL entry point to appear here exactly once).
pub fn all_kernels() -> Vec<&'static KernelDecl> {
    [
        bitonic::KERNELS,
        coherent_gen::KERNELS,
        csd::KERNELS,
        effects::KERNELS,
        frame::KERNELS,
        hit_keys::KERNELS,
        keys::KERNELS,
        origin_histogram::KERNELS,
        primary::KERNELS,
        radix::KERNELS,
        rle::KERNELS,
        scan::KERNELS,
        tile_sort::KERNELS,
        trace::KERNELS,
    ]
    .into_iter()
    .flatten()
    .copied()
    .collect()
}
