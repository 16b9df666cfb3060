//! The declared bindings of every kernel (WGSL entry point), in the style
//! of vello's `vello_shaders`: each pass module states, next to the code
//! that records it, a [`KernelDecl`] per entry point listing `(binding
//! number, name, kind)` for group 0. [`crate::kernel::Kernel::bind`] binds
//! buffers by these names (a missing or unknown name is a
//! [`crate::GpuError::Binding`]), and the test
//! `crates/gpu/tests/bindings_reflection.rs` checks every declaration
//! against naga's reflection of the composed WGSL (the bindings the entry
//! point uses, their numbers, names and address spaces) together with the
//! sizes and field offsets of the `#[repr(C)]` structs mirrored in WGSL.
//!
//! The names are the WGSL variable names, so the shader, the table and the
//! `bind` call read the same.

/// How an entry point uses a binding (the WGSL address space and access).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>`.
    ReadOnly,
    /// `var<storage, read_write>`.
    ReadWrite,
}

/// One binding of group 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Binding {
    /// `@binding(number)`.
    pub number: u32,
    /// The WGSL variable's name.
    pub name: &'static str,
    /// Its address space and access.
    pub kind: BindingKind,
}

/// A `var<uniform>` at `number`.
pub const fn uniform(number: u32, name: &'static str) -> Binding {
    Binding { number, name, kind: BindingKind::Uniform }
}

/// A `var<storage, read>` at `number`.
pub const fn read(number: u32, name: &'static str) -> Binding {
    Binding { number, name, kind: BindingKind::ReadOnly }
}

/// A `var<storage, read_write>` at `number`.
pub const fn read_write(number: u32, name: &'static str) -> Binding {
    Binding { number, name, kind: BindingKind::ReadWrite }
}

/// The bindings of one entry point of one WGSL pass file: exactly the
/// group-0 bindings the entry point uses (wgpu derives the pipeline's
/// layout from the same set).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KernelDecl {
    /// The pass file, relative to `shaders/`.
    pub file: &'static str,
    /// The entry point.
    pub entry: &'static str,
    /// Its bindings (any order; numbers and names unique).
    pub bindings: &'static [Binding],
}

impl KernelDecl {
    /// The binding named `name`.
    pub fn binding(&self, name: &str) -> Option<&Binding> {
        self.bindings.iter().find(|b| b.name == name)
    }

    /// The declared names, for error messages.
    pub fn names(&self) -> String {
        self.bindings.iter().map(|b| b.name).collect::<Vec<_>>().join(", ")
    }
}
