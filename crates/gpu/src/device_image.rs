//! The AO image left on the device for a host application
//! ([`GpuRenderer::render_to_buffer`](crate::GpuRenderer::render_to_buffer)):
//! each tile's AO rows are copied on the GPU into the host's buffer, at
//! their place in the frame's region, and nothing is read back.

use crate::context::{GpuContext, GpuError};
use rayorder_core::tile::TileRect;

/// Bytes of one AO value in the host's buffer (an `f32`, contract section 4).
pub const AO_VALUE_BYTES: u64 = 4;

/// Refuses a host buffer that cannot hold the AO of `region` (one `f32` a
/// pixel, row-major, from byte 0) or that copies cannot write
/// (`COPY_DST` missing), before any pass runs.
pub(crate) fn check_target(target: &wgpu::Buffer, region: &TileRect) -> Result<(), GpuError> {
    let needed = region.pixels() * AO_VALUE_BYTES;
    if !target.usage().contains(wgpu::BufferUsages::COPY_DST) {
        return Err(GpuError::Target(format!(
            "the AO target buffer ({:?}) needs BufferUsages::COPY_DST: the AO is copied into it on the device",
            target.usage()
        )));
    }
    if target.size() < needed {
        return Err(GpuError::Target(format!(
            "the AO target buffer holds {} bytes; the {}x{} region needs {needed} (4 bytes a pixel)",
            target.size(),
            region.width,
            region.height
        )));
    }
    Ok(())
}

/// Copies the AO of `tile` (`ao_image`: `f32` per tile pixel, row-major)
/// into `target` at its place in `region` and submits the copy. The host's
/// later submissions on the same queue see it: wgpu orders a queue's
/// submissions, so no wait is needed.
pub(crate) fn copy_tile(
    ctx: &GpuContext,
    ao_image: &wgpu::Buffer,
    tile: &TileRect,
    region: &TileRect,
    target: &wgpu::Buffer,
) {
    let mut encoder =
        ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("AO to host buffer") });
    let row_bytes = tile.width as u64 * AO_VALUE_BYTES;
    let at = |y: u32, x: u32| ((y - region.y) as u64 * region.width as u64 + (x - region.x) as u64) * AO_VALUE_BYTES;
    if tile.width == region.width {
        // Whole rows: the tile is one run of the region's pixels.
        encoder.copy_buffer_to_buffer(ao_image, 0, target, at(tile.y, region.x), row_bytes * tile.height as u64);
    } else {
        for row in 0..tile.height {
            encoder.copy_buffer_to_buffer(
                ao_image,
                row as u64 * row_bytes,
                target,
                at(tile.y + row, tile.x),
                row_bytes,
            );
        }
    }
    ctx.queue.submit([encoder.finish()]);
}
