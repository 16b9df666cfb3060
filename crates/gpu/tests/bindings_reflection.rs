//! The Rust side of every shader against naga's reflection of the WGSL
//! (no device needed):
//!
//! 1. every entry point of every pass file under `shaders/` has exactly
//!    one declaration in [`passes::all_kernels`], and the declaration lists
//!    exactly the group-0 bindings the entry point uses (naga's
//!    per-entry-point global usage), with the same numbers, names and
//!    kinds (uniform, storage read-only, storage read-write);
//! 2. every `#[repr(C)]` record mirrored in WGSL has the size of the WGSL
//!    struct of its name (naga's layouter) and the same field offsets, in
//!    every pass module that has it; every WGSL struct a binding holds is
//!    in that list, and every WGSL member is checked unless it is padding.
//!
//! This is the guard that the "mirrors ..." comments of the structs point to.

use naga::{AddressSpace, StorageAccess, TypeInner};
use rayorder_gpu::bindings::{Binding, BindingKind};
use rayorder_gpu::shader;
use std::collections::{BTreeMap, BTreeSet};
use std::mem::{offset_of, size_of};

/// A pass file composed, parsed and validated.
struct Reflected {
    path: &'static str,
    module: naga::Module,
    info: naga::valid::ModuleInfo,
}

fn pass_files() -> Vec<&'static str> {
    shader::SOURCES.iter().map(|(p, _)| *p).filter(|p| !p.starts_with("shared/")).collect()
}

fn reflect(path: &'static str) -> Reflected {
    let composed = shader::compose(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let module = naga::front::wgsl::parse_str(&composed.text)
        .unwrap_or_else(|e| panic!("{path}: {}", e.emit_to_string(&composed.text)));
    let mut validator =
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
    let info = validator.validate(&module).unwrap_or_else(|e| panic!("{path}: {}", e.emit_to_string(&composed.text)));
    Reflected { path, module, info }
}

fn all_reflected() -> Vec<Reflected> {
    pass_files().into_iter().map(reflect).collect()
}

fn kind_name(kind: BindingKind) -> &'static str {
    match kind {
        BindingKind::Uniform => "uniform",
        BindingKind::ReadOnly => "read",
        BindingKind::ReadWrite => "read_write",
    }
}

/// The group-0 bindings entry point `index` uses, by number, or why one
/// cannot be declared.
fn used_bindings(r: &Reflected, index: usize) -> Result<BTreeMap<u32, (String, BindingKind)>, String> {
    let usage = r.info.get_entry_point(index);
    let mut used = BTreeMap::new();
    for (handle, var) in r.module.global_variables.iter() {
        let Some(binding) = &var.binding else { continue };
        if usage[handle].is_empty() {
            continue;
        }
        let name = var.name.clone().unwrap_or_default();
        if binding.group != 0 {
            return Err(format!("`{name}` is in group {}; the kernels bind group 0 only", binding.group));
        }
        let kind = match var.space {
            AddressSpace::Uniform => BindingKind::Uniform,
            AddressSpace::Storage { access } if access.contains(StorageAccess::STORE) => BindingKind::ReadWrite,
            AddressSpace::Storage { .. } => BindingKind::ReadOnly,
            other => return Err(format!("`{name}` is in address space {other:?}, which no declaration can name")),
        };
        if let Some((other, _)) = used.insert(binding.binding, (name.clone(), kind)) {
            return Err(format!("`{name}` and `{other}` both use binding {}", binding.binding));
        }
    }
    Ok(used)
}

/// The declaration a test failure suggests for `used`.
fn suggestion(used: &BTreeMap<u32, (String, BindingKind)>) -> String {
    let items: Vec<String> = used.iter().map(|(n, (name, k))| format!("{}({n}, \"{name}\")", kind_name(*k))).collect();
    format!("bindings: &[{}]", items.join(", "))
}

#[test]
fn every_entry_point_has_a_declaration_matching_its_bindings() {
    let decls = rayorder_gpu::passes::all_kernels();
    let mut errors = Vec::new();
    let mut declared = BTreeSet::new();
    for d in &decls {
        if !declared.insert((d.file, d.entry)) {
            errors.push(format!("{}:{} is declared twice", d.file, d.entry));
        }
        let numbers: BTreeSet<u32> = d.bindings.iter().map(|b| b.number).collect();
        let names: BTreeSet<&str> = d.bindings.iter().map(|b| b.name).collect();
        if numbers.len() != d.bindings.len() || names.len() != d.bindings.len() {
            errors.push(format!("{}:{}: a binding number or name is declared twice", d.file, d.entry));
        }
    }
    let mut entries = BTreeSet::new();
    for r in all_reflected() {
        for (i, ep) in r.module.entry_points.iter().enumerate() {
            let at = format!("{}:{}", r.path, ep.name);
            entries.insert((r.path, ep.name.clone()));
            let used = match used_bindings(&r, i) {
                Ok(u) => u,
                Err(e) => {
                    errors.push(format!("{at}: {e}"));
                    continue;
                }
            };
            let Some(decl) = decls.iter().find(|d| d.file == r.path && d.entry == ep.name) else {
                errors.push(format!("{at} has no Rust declaration; it uses {}", suggestion(&used)));
                continue;
            };
            let want: BTreeMap<u32, (String, BindingKind)> =
                decl.bindings.iter().map(|b: &Binding| (b.number, (b.name.to_string(), b.kind))).collect();
            if want != used {
                errors.push(format!("{at}: declared {} but the WGSL uses {}", suggestion(&want), suggestion(&used)));
            }
        }
    }
    for d in &decls {
        if !entries.contains(&(d.file, d.entry.to_string())) {
            errors.push(format!("{}:{} is declared but no such entry point exists", d.file, d.entry));
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
    // Every entry point is covered by now; say how many, so that a file
    // with no entry point cannot pass unseen.
    assert_eq!(entries.len(), decls.len());
    assert!(entries.len() >= 40, "only {} entry points found", entries.len());
}

/// The trace passes compiled for the wide layout (`shared/bvh.wgsl`
/// swapped for `shared/cwbvh.wgsl`, `passes::trace::layout_swaps`) use
/// exactly the bindings declared for them, as the binary variant does; the
/// wide node buffer is read as rows of `vec4<u32>`, five per 80-byte
/// `CwbvhNode`.
#[test]
fn trace_passes_declare_the_wide_layout_bindings_too() {
    use rayorder_core::settings::BvhLayout;
    use rayorder_gpu::passes::trace::{layout_swaps, KERNELS};
    assert_eq!(size_of::<rayorder_core::bvh::CwbvhNode>(), 5 * 16);
    let mut errors = Vec::new();
    for layout in BvhLayout::ALL {
        for decl in KERNELS {
            let composed = shader::compose_with(decl.file, layout_swaps(layout)).unwrap();
            let module = naga::front::wgsl::parse_str(&composed.text)
                .unwrap_or_else(|e| panic!("{} {layout}: {}", decl.file, e.emit_to_string(&composed.text)));
            let mut validator =
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
            let info = validator
                .validate(&module)
                .unwrap_or_else(|e| panic!("{} {layout}: {}", decl.file, e.emit_to_string(&composed.text)));
            let r = Reflected { path: decl.file, module, info };
            let index = r.module.entry_points.iter().position(|e| e.name == decl.entry).unwrap();
            let used = used_bindings(&r, index).unwrap();
            let want: BTreeMap<u32, (String, BindingKind)> =
                decl.bindings.iter().map(|b: &Binding| (b.number, (b.name.to_string(), b.kind))).collect();
            if want != used {
                errors.push(format!(
                    "{}:{} {layout}: declared {} but uses {}",
                    decl.file,
                    decl.entry,
                    suggestion(&want),
                    suggestion(&used)
                ));
            }
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

/// A Rust record and the WGSL struct it mirrors: size and the offsets of
/// the fields both name alike (padding aside).
struct Mirror {
    rust: &'static str,
    wgsl: &'static str,
    size: usize,
    fields: Vec<(&'static str, usize)>,
}

macro_rules! mirror {
    ($ty:ty => $wgsl:literal { $($field:ident),* $(,)? }) => {
        Mirror {
            rust: stringify!($ty),
            wgsl: $wgsl,
            size: size_of::<$ty>(),
            fields: vec![$((stringify!($field), offset_of!($ty, $field))),*],
        }
    };
}

fn mirrors() -> Vec<Mirror> {
    use rayorder_core::bvh::{BvhNode, BvhTriangle};
    use rayorder_core::keys::KeyParams;
    use rayorder_core::layout::{AoParams, AoRay, HitPoint, PrimaryHit, SurfaceTriangle};
    use rayorder_core::light::{GpuLight, ShadeLitParams, ShadowParams};
    use rayorder_core::texture::{TexMaterial, TextureInfo, TriangleUv};
    use rayorder_gpu::passes::bitonic::BitonicParams;
    use rayorder_gpu::passes::coherent_gen::CoherentGenParams;
    use rayorder_gpu::passes::effects::TextureParams;
    use rayorder_gpu::passes::frame::{RangeUniform, ShadeUniform};
    use rayorder_gpu::passes::hit_keys::HaltonUniform;
    use rayorder_gpu::passes::keys::{KeyBatch, KeyEdges};
    use rayorder_gpu::passes::primary::CameraUniform;
    use rayorder_gpu::passes::radix::{RadixParams, RadixPlan};
    use rayorder_gpu::passes::rle::RleParams;
    use rayorder_gpu::passes::scan::ScanParams;
    use rayorder_gpu::passes::tile_sort::TileSortParams;
    use rayorder_gpu::passes::trace::TraceParams;
    vec![
        mirror!(AoRay => "AoRay" { origin, t_max, dir, hit }),
        mirror!(PrimaryHit => "PrimaryHit" { t, u, v, prim }),
        mirror!(HitPoint => "HitPoint" { position, pixel, geometric_normal, material, shading_normal, cos_view }),
        mirror!(SurfaceTriangle => "SurfaceTriangle" { v0, material, v1, has_normals, v2, n0, n1, n2 }),
        mirror!(AoParams => "AoParams" { spp, scramble, radius, hit_count }),
        mirror!(KeyParams => "KeyParams" { aabb_min, grid, inv_extent, grid_table }),
        mirror!(GpuLight => "GpuLight" { position, kind, direction, range, radiance, spot_scale, spot_offset }),
        mirror!(ShadowParams => "ShadowParams" { hit_count, light_count, light_major, first, count }),
        mirror!(ShadeLitParams => "ShadeLitParams" { background, pixels, materials, textured, ambient }),
        mirror!(TexMaterial => "TexMaterial" { base_color, texture }),
        mirror!(TextureInfo => "TextureInfo" { offset, width, height }),
        mirror!(TriangleUv => "TriangleUv" { uv0, uv1, uv2, has_uvs }),
        mirror!(BvhNode => "BvhNode" { lo0, child0, hi0, count0, lo1, child1, hi1, count1 }),
        mirror!(BvhTriangle => "BvhTriangle" { v0, prim, v1, v2 }),
        mirror!(TraceParams => "TraceParams" { count, width, height, hit_count, k0, k_count, intersector }),
        mirror!(CameraUniform => "CameraUniform" {
            eye, width, forward, height, right, tan_half_fov, up, aspect, tile_x, tile_y, tile_width, tile_height
        }),
        mirror!(RangeUniform => "Range" { first, count }),
        mirror!(ShadeUniform => "ShadeUniform" { background, pixels, materials }),
        mirror!(KeyEdges => "KeyEdges" { cos_theta, phi_cos, phi_sin }),
        mirror!(KeyBatch => "KeyBatch" { count, offset }),
        mirror!(HaltonUniform => "HaltonTable" { rows }),
        mirror!(RadixParams => "RadixParams" { n, slot, tiles, recount, lanecnt_base }),
        mirror!(RadixPlan => "RadixPlan" { or_keys, or_not_keys, passes, varying_mask, shifts, sweep, copy }),
        mirror!(RadixPlan => "RadixPlanAtomic" { or_keys, or_not_keys, passes, varying_mask, shifts, sweep, copy }),
        mirror!(BitonicParams => "BitonicParams" { n, m, k, j }),
        mirror!(ScanParams => "ScanParams" { count, tiles, has_carry, write_total }),
        mirror!(TileSortParams => "TileSortParams" { count }),
        mirror!(CoherentGenParams => "CoherentGenParams" { count, salt }),
        mirror!(RleParams => "RleParams" { n }),
        mirror!(TextureParams => "TextureParams" { count, materials, textures }),
    ]
}

/// The struct a binding holds: the uniform's type or a storage array's element.
fn bound_struct(module: &naga::Module, ty: naga::Handle<naga::Type>) -> Option<String> {
    let t = &module.types[ty];
    match &t.inner {
        TypeInner::Struct { .. } => t.name.clone(),
        TypeInner::Array { base, .. } => match &module.types[*base].inner {
            TypeInner::Struct { .. } => module.types[*base].name.clone(),
            _ => None,
        },
        _ => None,
    }
}

#[test]
fn mirrored_structs_have_the_rust_size_and_offsets() {
    let mirrors = mirrors();
    let mut errors = Vec::new();
    let mut found: BTreeMap<&str, usize> = BTreeMap::new();
    let mut bound = BTreeSet::new();
    for r in all_reflected() {
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(r.module.to_ctx()).unwrap_or_else(|e| panic!("{}: layout: {e}", r.path));
        for (_, var) in r.module.global_variables.iter() {
            if var.binding.is_some() {
                if let Some(name) = bound_struct(&r.module, var.ty) {
                    bound.insert((name, r.path));
                }
            }
        }
        for (handle, ty) in r.module.types.iter() {
            let (Some(name), TypeInner::Struct { members, span }) = (&ty.name, &ty.inner) else { continue };
            let Some(m) = mirrors.iter().find(|m| m.wgsl == name) else { continue };
            *found.entry(m.wgsl).or_default() += 1;
            let at = format!("{}: struct {name} (Rust {})", r.path, m.rust);
            let size = layouter[handle].size as usize;
            if size != m.size || *span as usize != m.size {
                errors.push(format!("{at}: WGSL size {size} (span {span}), Rust size_of {}", m.size));
            }
            for member in members {
                let field = member.name.as_deref().unwrap_or("");
                match m.fields.iter().find(|(f, _)| *f == field) {
                    Some(&(_, offset)) if offset != member.offset as usize => {
                        errors.push(format!("{at}: `{field}` at WGSL offset {}, Rust offset {offset}", member.offset))
                    }
                    Some(_) => {}
                    None if field.starts_with("pad") => {}
                    None => errors.push(format!("{at}: member `{field}` has no Rust field of that name")),
                }
            }
            for (field, _) in &m.fields {
                if !members.iter().any(|mb| mb.name.as_deref() == Some(field)) {
                    errors.push(format!("{at}: Rust field `{field}` has no WGSL member of that name"));
                }
            }
        }
    }
    for m in &mirrors {
        if !found.contains_key(m.wgsl) {
            errors.push(format!("{} mirrors WGSL struct {}, which no pass file has", m.rust, m.wgsl));
        }
    }
    for (name, path) in &bound {
        if !mirrors.iter().any(|m| m.wgsl == name) {
            errors.push(format!("{path}: binding of struct {name}, which has no Rust mirror in this test"));
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
    assert_eq!(mirrors.len(), 30);
}

/// `Range` (and `RleParams`) are defined once, in `shaders/shared/`.
#[test]
fn records_are_defined_once() {
    let mut defined: BTreeMap<String, Vec<&str>> = BTreeMap::new();
    for (path, text) in shader::SOURCES {
        for line in text.lines() {
            if let Some(rest) = line.trim_start().strip_prefix("struct ") {
                let name = rest.split(|c: char| !c.is_alphanumeric() && c != '_').next().unwrap_or("");
                defined.entry(name.to_string()).or_default().push(path);
            }
        }
    }
    let twice: Vec<String> =
        defined.iter().filter(|(_, f)| f.len() > 1).map(|(n, f)| format!("struct {n} in {}", f.join(", "))).collect();
    assert!(twice.is_empty(), "define these once in shaders/shared/: {}", twice.join("; "));
}

/// `Kernel::bind` checks the names against the declaration: an unknown,
/// repeated or missing name, or uniform bytes for a storage binding, is a
/// `GpuError::Binding` rather than a wgpu validation panic.
#[test]
fn bind_by_name_checks_the_declaration() {
    use rayorder_gpu::kernel::{storage, Arg, Kernel};
    use rayorder_gpu::passes::primary::{CameraUniform, PRIMARY_RAYS};
    use rayorder_gpu::GpuError;
    let Some(ctx) = rayorder_gpu::context::test_context() else { return };
    let kernel = Kernel::new(&ctx, &PRIMARY_RAYS).expect("primary_rays compiles");
    let rays = storage(&ctx, "rays", 64);
    let cam = CameraUniform::default();
    let is_binding_error = |r: Result<wgpu::BindGroup, GpuError>| matches!(r, Err(GpuError::Binding(_)));
    assert!(kernel.bind(&ctx, &[("camera", Arg::uniform(&cam)), ("rays", (&rays).into())]).is_ok());
    assert!(is_binding_error(kernel.bind(&ctx, &[("camera", Arg::uniform(&cam))])), "missing `rays`");
    assert!(is_binding_error(
        kernel.bind(&ctx, &[("camera", Arg::uniform(&cam)), ("rays", (&rays).into()), ("hits", (&rays).into())])
    ));
    assert!(is_binding_error(
        kernel.bind(&ctx, &[("camera", Arg::uniform(&cam)), ("rays", (&rays).into()), ("rays", (&rays).into())])
    ));
    assert!(is_binding_error(kernel.bind(&ctx, &[("camera", Arg::uniform(&cam)), ("rays", Arg::uniform(&cam))])));
    ctx.check_errors("the bind checks").expect("no wgpu error");
}
