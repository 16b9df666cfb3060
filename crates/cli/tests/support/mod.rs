//! Helpers of the CLI tests that more than one check uses.

pub mod page;
