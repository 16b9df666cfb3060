//! One module per pass (or family of passes sharing a WGSL file).

pub mod primary;
