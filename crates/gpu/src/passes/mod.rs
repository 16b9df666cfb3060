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
