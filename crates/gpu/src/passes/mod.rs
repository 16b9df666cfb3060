//! One module per pass (or family of passes sharing a WGSL file).

pub mod primary;
pub mod scan;
pub mod frame;
pub mod trace;
pub mod keys;
pub mod radix;
pub mod bitonic;
pub mod rle;
pub mod csd;
pub mod reorder;
