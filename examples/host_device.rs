//! A host application's device: the host makes its own wgpu instance,
//! adapter and device, hands them to rayorder with
//! [`GpuContext::from_device`], renders AO into a buffer of its own with
//! [`GpuRenderer::render_to_buffer`], and then uses that AO on the device
//! in a compute pass of its own (no readback of the image): the pass turns
//! the AO into an RGBA8 texture, as an engine would to display or bake it,
//! and sums the AO's sample counts into one atomic, the only number read
//! back, for the printout.
//!
//! ```text
//! cargo run --release --example host_device            # built-in corner
//! cargo run --release --example host_device -- city    # another built-in scene
//! ```
//!
//! `cargo test` runs it too (it is built with `test = true`): its test
//! checks that the host's sum equals the one of the same frame read back
//! with [`GpuRenderer::render`], an exact integer. Like every GPU test it
//! fails without an adapter, unless `RAYORDER_SKIP_GPU=1` (never under `CI`).

use rayorder::core::settings::FrameSettings;
use rayorder::gpu::{GpuContext, GpuRenderer, AO_VALUE_BYTES};
use std::error::Error;

/// The host's compute pass: per pixel, the AO as a grey RGBA8 texel, and
/// `round(ao * spp)` (the unoccluded samples, an integer, contract section 4)
/// added to a counter.
const HOST_PASS: &str = r#"
struct Frame { width: u32, height: u32, spp: u32, pad: u32 }
@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> ao: array<f32>;
@group(0) @binding(2) var image: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(3) var<storage, read_write> visible_samples: atomic<u32>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= frame.width || id.y >= frame.height) {
        return;
    }
    let a = ao[id.y * frame.width + id.x];
    textureStore(image, vec2<i32>(id.xy), vec4<f32>(a, a, a, 1.0));
    atomicAdd(&visible_samples, u32(round(a * f32(frame.spp))));
}
"#;

/// What the host computed from the AO on its device.
struct HostResult {
    /// Unoccluded AO samples summed over the image (the host pass's counter).
    visible_samples: u64,
    /// The same sum from a frame read back with `GpuRenderer::render`.
    visible_samples_read_back: u64,
    /// The adapter.
    adapter: String,
    /// Width, height, spp.
    size: (u32, u32, u32),
}

/// The host's device: its own instance and adapter, with the adapter's limits.
fn host_device() -> Result<(wgpu::Device, wgpu::Queue, wgpu::AdapterInfo), Box<dyn Error>> {
    let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    descriptor.backends = wgpu::Backends::PRIMARY;
    let instance = wgpu::Instance::new(descriptor);
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("host device"),
        required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    Ok((device, queue, adapter.get_info()))
}

fn run(scene_name: &str) -> Result<HostResult, Box<dyn Error>> {
    let (device, queue, info) = host_device()?;
    let adapter = format!("{} ({:?})", info.name, info.backend);
    // rayorder shares the host's device and queue (both are handles).
    let ctx = GpuContext::from_device(device.clone(), queue.clone(), info);
    let scene = rayorder::scene::builtin::build(scene_name)?;
    let renderer = GpuRenderer::new(&ctx, &scene)?;
    let camera = scene.camera_or_framed();
    let settings = FrameSettings { width: 160, height: 120, spp: 16, ..Default::default() };
    let (w, h) = (settings.width, settings.height);

    // The host's AO buffer: rayorder copies into it; the host's pass reads it.
    let ao = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("host AO"),
        size: w as u64 * h as u64 * AO_VALUE_BYTES,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let report = renderer.render_to_buffer(&camera, &settings, &ao)?;
    println!(
        "{}: {}x{} x {} spp, {} AO rays, {:.2} ms, AO left on the device ({})",
        report.scene, w, h, settings.spp, report.ao_rays, report.total_ms, report.ao_checksum
    );

    // The host's own pass over the AO, on the same queue after the copy.
    let image = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host AO image"),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let frame = [w, h, settings.spp, 0u32];
    let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("host frame constants"),
        size: 16,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&frame_buffer, 0, bytemuck::cast_slice(&frame));
    let counter = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("host visible samples"),
        size: 4,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("host counter readback"),
        size: 4,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host pass"),
        source: wgpu::ShaderSource::Wgsl(HOST_PASS.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("host pass"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let view = image.create_view(&Default::default());
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("host pass"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: ao.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&view) },
            wgpu::BindGroupEntry { binding: 3, resource: counter.as_entire_binding() },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.clear_buffer(&counter, 0, None);
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(w.div_ceil(8), h.div_ceil(8), 1);
    }
    encoder.copy_buffer_to_buffer(&counter, 0, &readback, 0, 4);
    queue.submit([encoder.finish()]);
    let slice = readback.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely())?;
    let visible_samples = u32::from_le_bytes(slice.get_mapped_range()?[..4].try_into()?) as u64;
    readback.unmap();

    // The same frame read back, for the comparison.
    let frame = renderer.render(&camera, &settings)?;
    let visible_samples_read_back = frame.ao.iter().map(|&a| (a * settings.spp as f32).round() as u64).sum();
    Ok(HostResult { visible_samples, visible_samples_read_back, adapter, size: (w, h, settings.spp) })
}

fn main() -> Result<(), Box<dyn Error>> {
    let scene = std::env::args().nth(1).unwrap_or_else(|| "corner".to_string());
    let r = run(&scene)?;
    let (w, h, spp) = r.size;
    println!(
        "{}: the host's pass read the AO on the device: {} of {} samples unoccluded (mean AO {:.4}); read back: {}",
        r.adapter,
        r.visible_samples,
        w as u64 * h as u64 * spp as u64,
        r.visible_samples as f64 / (w as f64 * h as f64 * spp as f64),
        r.visible_samples_read_back
    );
    if r.visible_samples != r.visible_samples_read_back {
        return Err("the AO on the device differs from the AO read back".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    /// The AO the host's pass read on the device is the AO `render` reads
    /// back: the same count of unoccluded samples, exactly.
    #[test]
    fn the_host_pass_reads_the_frames_ao_on_the_device() {
        let skip = std::env::var("RAYORDER_SKIP_GPU").is_ok_and(|v| v == "1") && std::env::var_os("CI").is_none();
        match super::run("corner") {
            Ok(r) => {
                assert_eq!(r.visible_samples, r.visible_samples_read_back);
                assert!(r.visible_samples > 0);
            }
            Err(e) if skip && e.to_string().contains("adapter") => {
                eprintln!("skipping the host-device example (RAYORDER_SKIP_GPU=1): {e}")
            }
            Err(e) => panic!("host-device example: {e}"),
        }
    }
}
