//! One module per pass (or family of passes sharing a WGSL file).

pub mod bitonic;
pub mod csd;
pub mod effects;
pub mod frame;
pub mod keys;
pub mod primary;
pub mod radix;
pub mod reorder;
pub mod rle;
pub mod scan;
pub mod trace;

use crate::bindings::KernelDecl;

/// Every kernel declaration of every pass module (the reflection test
/// requires each WGSL entry point to appear here exactly once).
pub fn all_kernels() -> Vec<&'static KernelDecl> {
    [
        bitonic::KERNELS,
        csd::KERNELS,
        effects::KERNELS,
        frame::KERNELS,
        keys::KERNELS,
        primary::KERNELS,
        radix::KERNELS,
        rle::KERNELS,
        scan::KERNELS,
        trace::KERNELS,
    ]
    .into_iter()
    .flatten()
    .copied()
    .collect()
}
