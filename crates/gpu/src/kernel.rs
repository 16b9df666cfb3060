//! Compute pipelines, buffers, dispatch and timing: the small toolkit
//! every pass is written with.

use crate::bindings::{BindingKind, KernelDecl};
use crate::context::{GpuContext, GpuError};
use crate::shader;
use bytemuck::Pod;

/// A compute pipeline built from one entry point of a pass's WGSL file,
/// with the entry point's declared bindings ([`KernelDecl`]). Its bind
/// group layout is derived from the shader; [`Kernel::bind`] fills it by
/// binding name, checked against the declaration.
pub struct Kernel {
    /// `file:entry`, for timings and errors.
    pub name: String,
    decl: &'static KernelDecl,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

/// What one binding of [`Kernel::bind`] gets.
#[derive(Clone, Copy, Debug)]
pub enum Arg<'a> {
    /// A whole buffer (storage, or a uniform buffer made beforehand).
    Buffer(&'a wgpu::Buffer),
    /// The bytes of a uniform, uploaded to a new uniform buffer by
    /// [`Kernel::bind`] (only for [`BindingKind::Uniform`] bindings).
    Uniform(&'a [u8]),
}

impl<'a> Arg<'a> {
    /// The bytes of `value`, for a uniform binding.
    pub fn uniform<T: Pod>(value: &'a T) -> Self {
        Arg::Uniform(bytemuck::bytes_of(value))
    }
}

impl<'a> From<&'a wgpu::Buffer> for Arg<'a> {
    fn from(buffer: &'a wgpu::Buffer) -> Self {
        Arg::Buffer(buffer)
    }
}

impl Kernel {
    /// Compiles the entry point `decl` declares (of `shaders/{decl.file}`,
    /// with its shared files). The WGSL is validated by naga first, so an
    /// error names the original file and line; wgpu's own validation errors
    /// are captured rather than left to panic.
    pub fn new(ctx: &GpuContext, decl: &'static KernelDecl) -> Result<Self, GpuError> {
        Self::with_constants(ctx, decl, &[])
    }

    /// As [`Kernel::new`], overriding pipeline-overridable constants.
    pub fn with_constants(
        ctx: &GpuContext,
        decl: &'static KernelDecl,
        constants: &[(&str, f64)],
    ) -> Result<Self, GpuError> {
        Self::build(ctx, decl, constants, &[], wgpu::ShaderRuntimeChecks::checked())
    }

    /// As [`Kernel::with_constants`], composing the WGSL with some required
    /// shared files replaced ([`shader::compose_with`]; the trace passes'
    /// BVH layout).
    pub fn with_swaps(
        ctx: &GpuContext,
        decl: &'static KernelDecl,
        constants: &[(&str, f64)],
        swaps: &[(&str, &str)],
    ) -> Result<Self, GpuError> {
        Self::build(ctx, decl, constants, swaps, wgpu::ShaderRuntimeChecks::checked())
    }

    /// As [`Kernel::with_constants`], from a shader module built without
    /// runtime bounds checks (`create_shader_module_trusted`; the checks
    /// cost 15-45% on memory-bound kernels on lavapipe).
    ///
    /// # Safety
    /// Every buffer index the entry point forms must be in bounds for every
    /// input the caller records it with; an out-of-range access is then
    /// undefined behaviour on the device.
    pub unsafe fn with_constants_unchecked(
        ctx: &GpuContext,
        decl: &'static KernelDecl,
        constants: &[(&str, f64)],
    ) -> Result<Self, GpuError> {
        Self::build(ctx, decl, constants, &[], wgpu::ShaderRuntimeChecks::unchecked())
    }

    fn build(
        ctx: &GpuContext,
        decl: &'static KernelDecl,
        constants: &[(&str, f64)],
        swaps: &[(&str, &str)],
        checks: wgpu::ShaderRuntimeChecks,
    ) -> Result<Self, GpuError> {
        let (path, entry) = (decl.file, decl.entry);
        let composed = shader::compose_with(path, swaps)?;
        shader::validate(&composed)?;
        let name = format!("{}:{entry}", path.trim_end_matches(".wgsl"));
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let desc =
            wgpu::ShaderModuleDescriptor { label: Some(path), source: wgpu::ShaderSource::Wgsl(composed.text.into()) };
        // SAFETY: with checked runtime checks this is `create_shader_module`;
        // unchecked ones are only reached through the unsafe
        // `with_constants_unchecked`, whose caller vouches for the indices.
        let module = unsafe { ctx.device.create_shader_module_trusted(desc, checks) };
        let pipeline = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(&name),
            layout: None,
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                zero_initialize_workgroup_memory: false,
            },
            cache: None,
        });
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Shader(format!("{name}: {err}")));
        }
        let layout = pipeline.get_bind_group_layout(0);
        Ok(Kernel { name, decl, pipeline, layout })
    }

    /// The entry point's declared bindings.
    pub fn decl(&self) -> &'static KernelDecl {
        self.decl
    }

    /// A bind group with each `(name, arg)` at the binding of that name
    /// (whole buffers; [`Arg::Uniform`] bytes are uploaded to a new uniform
    /// buffer, which the bind group keeps alive). Every declared binding
    /// must be given exactly once: an unknown, repeated or missing name, or
    /// uniform bytes for a storage binding, is a [`GpuError::Binding`].
    pub fn bind(&self, ctx: &GpuContext, args: &[(&str, Arg<'_>)]) -> Result<wgpu::BindGroup, GpuError> {
        let decl = self.decl;
        let fail = |what: String| GpuError::Binding(format!("{}: {what} (declared: {})", self.name, decl.names()));
        let mut given = vec![false; decl.bindings.len()];
        for (name, arg) in args {
            let i = decl
                .bindings
                .iter()
                .position(|b| b.name == *name)
                .ok_or_else(|| fail(format!("no binding named `{name}`")))?;
            if std::mem::replace(&mut given[i], true) {
                return Err(fail(format!("`{name}` given twice")));
            }
            if matches!(arg, Arg::Uniform(_)) && decl.bindings[i].kind != BindingKind::Uniform {
                return Err(fail(format!("uniform bytes for the storage binding `{name}`")));
            }
        }
        let missing: Vec<&str> = decl.bindings.iter().zip(&given).filter(|(_, g)| !**g).map(|(b, _)| b.name).collect();
        if !missing.is_empty() {
            return Err(fail(format!("no buffer for {}", missing.join(", "))));
        }
        // Uniform bytes first, so that the entries can borrow the buffers.
        let uploaded: Vec<Option<wgpu::Buffer>> = args
            .iter()
            .map(|(name, arg)| match arg {
                Arg::Uniform(bytes) => {
                    Some(init_buffer(ctx, &format!("{} {name}", self.name), bytes, 4, wgpu::BufferUsages::UNIFORM))
                }
                Arg::Buffer(_) => None,
            })
            .collect();
        let entries: Vec<wgpu::BindGroupEntry> = args
            .iter()
            .zip(&uploaded)
            .filter_map(|((name, arg), up)| {
                let buffer = match (arg, up) {
                    (Arg::Buffer(b), _) => *b,
                    (Arg::Uniform(_), up) => up.as_ref()?,
                };
                let binding = decl.binding(name)?.number;
                Some(wgpu::BindGroupEntry { binding, resource: buffer.as_entire_binding() })
            })
            .collect();
        Ok(ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&self.name),
            layout: &self.layout,
            entries: &entries,
        }))
    }

    /// The one helper of a 1-D pass: uploads the uniforms and binds `args`
    /// by name ([`Kernel::bind`]), then records one timer entry `label` of
    /// `items` items dispatching `ceil(items / per_group)` work groups
    /// (`per_group`: the items one work group handles).
    pub fn record(
        &self,
        ctx: &GpuContext,
        timer: &mut PassTimer<'_>,
        label: &str,
        items: u64,
        per_group: u32,
        args: &[(&str, Arg<'_>)],
    ) -> Result<(), GpuError> {
        let groups = u32::try_from(items.div_ceil(per_group.max(1) as u64))
            .map_err(|_| GpuError::Limits(format!("{}: {items} items need more than 2^32 work groups", self.name)))?;
        let bind = self.bind(ctx, args)?;
        timer.pass(label, items, |pass| self.dispatch(pass, &bind, groups));
        Ok(())
    }

    /// Records a dispatch of `groups` work groups (linearised over a 2-D
    /// grid when past the per-dimension limit; see `shared/dispatch.wgsl`).
    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, bind: &wgpu::BindGroup, groups: u32) {
        if groups == 0 {
            return;
        }
        let (x, y) = dispatch_size(groups);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind, &[]);
        pass.dispatch_workgroups(x, y, 1);
    }

    /// Records a dispatch whose work-group counts a previous dispatch wrote
    /// into `args` at byte `offset` (three `u32`s, x y z; a buffer made with
    /// [`wgpu::BufferUsages::INDIRECT`]). The shader linearises the grid as
    /// for [`Kernel::dispatch`]; a count of 0 dispatches nothing.
    pub fn dispatch_indirect(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        bind: &wgpu::BindGroup,
        args: &wgpu::Buffer,
        offset: u64,
    ) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind, &[]);
        pass.dispatch_workgroups_indirect(args, offset);
    }

    /// Records a dispatch of an explicit 3-D grid of work groups.
    pub fn dispatch_3d(&self, pass: &mut wgpu::ComputePass<'_>, bind: &wgpu::BindGroup, groups: [u32; 3]) {
        if groups.contains(&0) {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind, &[]);
        pass.dispatch_workgroups(groups[0], groups[1], groups[2]);
    }
}

/// The most work groups per dispatch dimension this project assumes
/// (lavapipe's and WebGPU's default limit).
pub const MAX_GROUPS_PER_DIM: u32 = 65_535;

/// `groups` work groups as a 2-D grid `(x, y)` with `x * y >= groups`,
/// `x <= 65,535`. The shader linearises `group.x + group.y * x` and
/// returns early past its item count.
pub fn dispatch_size(groups: u32) -> (u32, u32) {
    if groups <= MAX_GROUPS_PER_DIM {
        (groups, 1)
    } else {
        let y = groups.div_ceil(MAX_GROUPS_PER_DIM);
        (groups.div_ceil(y), y)
    }
}

/// Hands an error of a record method that returns nothing (its signature
/// is fixed) to the context, where the next [`GpuContext::check_errors`]
/// (every readback runs one) returns it.
pub(crate) fn defer(ctx: &GpuContext, result: Result<(), GpuError>) {
    if let Err(e) = result {
        ctx.defer_error(e.to_string());
    }
}

/// Usage of a storage buffer that can also be copied in and out.
pub const STORAGE: wgpu::BufferUsages =
    wgpu::BufferUsages::STORAGE.union(wgpu::BufferUsages::COPY_SRC).union(wgpu::BufferUsages::COPY_DST);

/// A storage buffer holding `data` (at least 16 bytes, so an empty array
/// still binds).
pub fn storage_init<T: Pod>(ctx: &GpuContext, label: &str, data: &[T]) -> wgpu::Buffer {
    init_buffer(ctx, label, bytemuck::cast_slice(data), 16, STORAGE)
}

/// A buffer of at least `min` bytes holding `bytes` (zero-padded to a
/// multiple of 4), made with `create_buffer` and filled with
/// `Queue::write_buffer` rather than `create_buffer_init`: on a lost device
/// wgpu's `create_buffer_init` panics (its mapped-at-creation range is
/// invalid), while this records an error that the frame's error scopes and
/// the device-lost check turn into [`crate::GpuError`] (issue 5).
fn init_buffer(ctx: &GpuContext, label: &str, bytes: &[u8], min: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    let size = (bytes.len() as u64).max(min).next_multiple_of(4);
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    if bytes.len() % 4 == 0 {
        ctx.queue.write_buffer(&buffer, 0, bytes);
    } else {
        let mut padded = bytes.to_vec();
        padded.resize(bytes.len().next_multiple_of(4), 0);
        ctx.queue.write_buffer(&buffer, 0, &padded);
    }
    buffer
}

/// An uninitialised storage buffer of `bytes` bytes (at least 16), rounded
/// up to whole vec4s: passes that read `u32` arrays as `vec4<u32>`s (the
/// radix sort's keys and values) can then read the last, partial vec4 from
/// the buffer itself.
pub fn storage(ctx: &GpuContext, label: &str, bytes: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16).next_multiple_of(16),
        usage: STORAGE,
        mapped_at_creation: false,
    })
}

/// A uniform buffer holding `value`.
pub fn uniform<T: Pod>(ctx: &GpuContext, label: &str, value: &T) -> wgpu::Buffer {
    init_buffer(ctx, label, bytemuck::bytes_of(value), 4, wgpu::BufferUsages::UNIFORM)
}

/// Fills `buffer` with deterministic noise (for tests: no pass may rely on
/// zeroed memory).
pub fn fill_noise(ctx: &GpuContext, buffer: &wgpu::Buffer, seed: u32) {
    let words = (buffer.size() / 4) as usize;
    let mut state = seed.wrapping_mul(0x9e37_79b9) | 1;
    let noise: Vec<u32> = (0..words)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        })
        .collect();
    ctx.queue.write_buffer(buffer, 0, bytemuck::cast_slice(&noise));
}

/// Reads `count` items of `T` from the start of `buffer`.
pub fn read_buffer<T: Pod>(ctx: &GpuContext, buffer: &wgpu::Buffer, count: usize) -> Result<Vec<T>, GpuError> {
    let bytes = (count * std::mem::size_of::<T>()) as u64;
    if bytes == 0 {
        return Ok(Vec::new());
    }
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: bytes.next_multiple_of(4),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, bytes.next_multiple_of(4));
    ctx.queue.submit([encoder.finish()]);
    let slice = staging.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.wait()?;
    // The callback has run after a completed wait; a lost device may never
    // run it, so a bounded wait keeps a readback from hanging.
    let outcome = rx.recv_timeout(std::time::Duration::from_secs(10)).map_err(|e| GpuError::Map(e.to_string()));
    ctx.check_errors("a readback")?;
    outcome?.map_err(|e| GpuError::Map(e.to_string()))?;
    let data = slice.get_mapped_range().map_err(|e| GpuError::Map(e.to_string()))?;
    let out = bytemuck::cast_slice::<u8, T>(&data[..bytes as usize]).to_vec();
    drop(data);
    staging.unmap();
    Ok(out)
}

/// Runs compute passes and times each: with timestamp queries around the
/// pass when the device has them, else by submitting the pass alone and
/// waiting (wall time).
pub struct PassTimer<'a> {
    ctx: &'a GpuContext,
    encoder: Option<wgpu::CommandEncoder>,
    queries: Option<(wgpu::QuerySet, wgpu::Buffer, u32)>,
    labels: Vec<(String, u64)>,
    wall: Vec<f64>,
}

/// The most passes one [`PassTimer`] can time with timestamps.
const MAX_TIMED_PASSES: u32 = 256;

impl<'a> PassTimer<'a> {
    /// A timer on `ctx`.
    pub fn new(ctx: &'a GpuContext) -> Self {
        let queries = ctx.features.timestamps.then(|| {
            let set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: MAX_TIMED_PASSES * 2,
            });
            let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: MAX_TIMED_PASSES as u64 * 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            (set, resolve, 0u32)
        });
        PassTimer { ctx, encoder: None, queries, labels: Vec::new(), wall: Vec::new() }
    }

    /// Records one compute pass named `label` processing `items` items.
    pub fn pass(&mut self, label: &str, items: u64, record: impl FnOnce(&mut wgpu::ComputePass<'_>)) {
        let encoder = self.encoder.get_or_insert_with(|| self.ctx.device.create_command_encoder(&Default::default()));
        let timestamp_writes = match &mut self.queries {
            Some((set, _, used)) if *used < MAX_TIMED_PASSES => {
                let i = *used;
                *used += 1;
                Some(wgpu::ComputePassTimestampWrites {
                    query_set: set,
                    beginning_of_pass_write_index: Some(2 * i),
                    end_of_pass_write_index: Some(2 * i + 1),
                })
            }
            _ => None,
        };
        let timed = timestamp_writes.is_some();
        {
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes });
            record(&mut pass);
        }
        self.labels.push((label.to_string(), items));
        if !timed {
            // No timestamps: submit this pass alone and time it on the wall.
            let start = std::time::Instant::now();
            if let Some(enc) = self.encoder.take() {
                self.ctx.queue.submit([enc.finish()]);
            }
            let _ = self.ctx.wait();
            self.wall.push(start.elapsed().as_secs_f64() * 1e3);
        } else {
            self.wall.push(f64::NAN);
        }
    }

    /// The passes recorded so far (the index of the next pass's entry in
    /// [`PassTimer::finish`]'s result).
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether no pass has been recorded.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Records a non-pass command (a copy) into the same encoder.
    pub fn encoder(&mut self) -> &mut wgpu::CommandEncoder {
        self.encoder.get_or_insert_with(|| self.ctx.device.create_command_encoder(&Default::default()))
    }

    /// Submits everything, waits, and returns `(label, ms, items)` per pass.
    pub fn finish(mut self) -> Result<Vec<(String, f64, u64)>, GpuError> {
        let mut encoder =
            self.encoder.take().unwrap_or_else(|| self.ctx.device.create_command_encoder(&Default::default()));
        let mut times = self.wall.clone();
        if let Some((set, resolve, used)) = &self.queries {
            if *used > 0 {
                encoder.resolve_query_set(set, 0..used * 2, resolve, 0);
                self.ctx.queue.submit([encoder.finish()]);
                let stamps: Vec<u64> = read_buffer(self.ctx, resolve, (*used * 2) as usize)?;
                let period = self.ctx.queue.get_timestamp_period() as f64;
                let mut q = 0usize;
                for t in times.iter_mut() {
                    if t.is_nan() {
                        *t = stamps[2 * q + 1].saturating_sub(stamps[2 * q]) as f64 * period / 1e6;
                        q += 1;
                    }
                }
            } else {
                self.ctx.queue.submit([encoder.finish()]);
            }
        } else {
            self.ctx.queue.submit([encoder.finish()]);
        }
        self.ctx.wait()?;
        Ok(self.labels.into_iter().zip(times).map(|((l, n), t)| (l, t, n)).collect())
    }
}
