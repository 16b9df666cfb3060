//! The reordering stage of the CPU reference renderer: keys, sort or
//! compress-sort-decompress, and the gather of the rays into the traced
//! order (spec section 7, paper section 3).

use crate::PassLog;
use rayorder_core::layout::AoRay;
use rayorder_core::order::{gather, order_rays_keyed, OrderError};
use rayorder_core::report::ReorderTimes;
use rayorder_core::settings::{FrameSettings, Order, SortKey};

/// Orders `rays` (slot order `h * N + k`) as `settings.order` says and
/// returns them gathered into that order, or `None` for `static-1d`,
/// whose order is the slot order itself. Records the phases in `log`
/// (pass names prefixed with `prefix`: `""` for the AO rays, `"shadow_"`
/// for the shadow rays, whose `N` is the light count) and `times`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn reorder(
    settings: &FrameSettings,
    prefix: &str,
    rays: &[AoRay],
    spp: u32,
    width: u32,
    height: u32,
    hit_of_pixel: &[u32],
    log: &mut PassLog,
    times: &mut ReorderTimes,
) -> Result<Option<Vec<AoRay>>, OrderError> {
    let n = rays.len() as u64;
    let order = settings.order;
    // The skipped reordering passes are named by the frame's pass plan.
    if order == Order::Static1d {
        return Ok(None);
    }
    let ordered = order_rays_keyed(order, settings.sort, settings.key, rays, width, height, spp, hit_of_pixel)?;
    let t = ordered.timings;
    let pass = |name: &str, ms: f64, items: u64| pass(&format!("{prefix}{name}"), ms, items);
    match order {
        Order::Static3d => {
            log.passes.push(pass("static_3d_order", t.total_ms, n));
            times.sort = Some(t.total_ms);
        }
        Order::Hash32 | Order::Hash192 => {
            let key_pass = match (order, settings.key) {
                (Order::Hash192, _) => "keys_hash192",
                (_, SortKey::Key64) => "keys_hash64",
                _ => "keys_hash32",
            };
            log.passes.push(pass("ray_aabb", t.aabb_ms, n));
            log.passes.push(pass(key_pass, t.keys_ms, n));
            log.passes.push(pass(&format!("sort_{}", settings.sort.name()), t.sort_ms, n));
            times.keys = Some(t.aabb_ms + t.keys_ms);
            times.sort = Some(t.sort_ms);
        }
        Order::Csd32 => {
            log.passes.push(pass("ray_aabb", t.aabb_ms, n));
            log.passes.push(pass("keys_hash32", t.keys_ms, n));
            log.passes.push(pass("csd_compress", t.compress_ms, n));
            log.passes.push(pass(&format!("csd_sort_{}", settings.sort.name()), t.sort_ms, n));
            log.passes.push(pass("csd_decompress", t.decompress_ms, n));
            times.keys = Some(t.aabb_ms + t.keys_ms);
            times.csd = Some(t.compress_ms + t.sort_ms + t.decompress_ms);
            times.csd_phases = Some([t.compress_ms, t.sort_ms, t.decompress_ms]);
        }
        Order::Static1d => {}
    }
    let mut out = vec![AoRay::default(); rays.len()];
    let (_, gather_ms) = log.run(&format!("{prefix}gather"), n, || gather(rays, &ordered.perm, &mut out));
    times.gather = Some(gather_ms);
    times.total = t.total_ms + gather_ms;
    Ok(Some(out))
}

fn pass(name: &str, ms: f64, items: u64) -> rayorder_core::report::PassReport {
    rayorder_core::report::PassReport { name: name.to_string(), ms, items }
}
