//! The GPU device: instance, adapter, device and queue, with the adapter's
//! limits and the optional features this project uses.

use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How long [`GpuContext::wait`] waits for submitted work before it calls
/// the device hung ([`GpuError::Timeout`]), unless
/// `RAYORDER_GPU_TIMEOUT_S` says otherwise: generous, since one bitonic
/// sort of 16.7M keys takes up to a minute on lavapipe.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(600);

/// Why no GPU context could be made.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter was found.
    #[error(
        "no GPU adapter found ({0}). On Linux without a GPU, install Mesa's lavapipe CPU Vulkan driver: \
         `apt-get install mesa-vulkan-drivers` (or run scripts/setup)"
    )]
    NoAdapter(String),
    /// The adapter refused the device.
    #[error("the GPU adapter refused to create a device: {0}")]
    RequestDevice(#[from] wgpu::RequestDeviceError),
    /// A GPU operation failed validation.
    #[error("GPU error during {during}: {message}")]
    Device {
        /// What was running.
        during: String,
        /// What wgpu said.
        message: String,
    },
    /// The device ran out of memory during a frame (wgpu's out-of-memory
    /// error scope caught it). The frame is abandoned; nothing is written.
    #[error("the GPU ran out of memory during {during}: {message}")]
    OutOfMemory {
        /// What was running.
        during: String,
        /// What wgpu said.
        message: String,
    },
    /// The device was lost (driver reset, removal, or `Device::destroy`),
    /// as the device-lost callback reported it.
    #[error("the GPU device was lost during {during}: {reason}")]
    DeviceLost {
        /// What was running.
        during: String,
        /// The callback's reason and message.
        reason: String,
    },
    /// Submitted work did not finish within the timeout: the device hung.
    #[error("the GPU did not finish {during} within {seconds} s (set RAYORDER_GPU_TIMEOUT_S to wait longer)")]
    Timeout {
        /// What was running.
        during: String,
        /// The timeout.
        seconds: u64,
    },
    /// Reading a buffer back failed.
    #[error("reading a GPU buffer back failed: {0}")]
    Map(String),
    /// A shader failed to compile (naga's message names the file and line).
    #[error("{0}")]
    Shader(String),
    /// A frame needs more than the device allows.
    #[error("{0}")]
    Limits(String),
    /// A bind group named a binding its kernel does not declare, or left
    /// a declared one out (`crate::bindings`).
    #[error("binding error: {0}")]
    Binding(String),
    /// The host's buffer for the AO (`GpuRenderer::render_to_buffer`)
    /// is too small or cannot be copied into.
    #[error("{0}")]
    Target(String),
    /// The frame settings are outside the stated limits.
    #[error(transparent)]
    Settings(#[from] rayorder_core::settings::SettingsError),
    /// The camera cannot produce rays.
    #[error(transparent)]
    Camera(#[from] rayorder_core::camera::CameraError),
    /// The BVH could not be built.
    #[error(transparent)]
    Accel(#[from] rayorder_accel::AccelError),
    /// A light of the scene is malformed (docs/spec-extensions.md E1).
    #[error(transparent)]
    Light(#[from] rayorder_core::light::LightError),
    /// `--order auto`'s probe of the frame failed (extension E9).
    #[error(transparent)]
    Probe(#[from] rayorder_core::auto::ProbeError),
}

impl GpuError {
    /// Whether the device itself failed (lost, out of memory, hung, or a
    /// readback that could not complete), as opposed to bad input or a
    /// frame refused before it started. The CLI exits with its own status
    /// for these (`rayorder render --help`).
    pub fn is_device_fault(&self) -> bool {
        matches!(
            self,
            GpuError::OutOfMemory { .. } | GpuError::DeviceLost { .. } | GpuError::Timeout { .. } | GpuError::Map(_)
        )
    }
}

/// The optional features found on the adapter and enabled on the device.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GpuFeatures {
    /// `TIMESTAMP_QUERY`: per-pass GPU times.
    pub timestamps: bool,
    /// `TIMESTAMP_QUERY_INSIDE_PASSES`.
    pub timestamps_inside_passes: bool,
    /// `SUBGROUP`: subgroup operations in shaders (enabled on the device
    /// only; naga rejects `enable subgroups;` in WGSL).
    pub subgroups: bool,
}

/// A wgpu device and queue with what we know of the adapter.
#[derive(Clone)]
pub struct GpuContext {
    /// The device.
    pub device: Arc<wgpu::Device>,
    /// Its queue.
    pub queue: Arc<wgpu::Queue>,
    /// Adapter name, driver and backend.
    pub info: wgpu::AdapterInfo,
    /// The device's limits.
    pub limits: wgpu::Limits,
    /// Optional features enabled.
    pub features: GpuFeatures,
    /// Set by the device-lost callback: the reason, once the device is lost.
    lost: Arc<Mutex<Option<String>>>,
    /// The first error no error scope caught (wgpu's default handler
    /// would panic on it), until [`GpuContext::check_errors`] takes it.
    uncaptured: Arc<Mutex<Option<String>>>,
    /// The device memory a frame may use, and where the number came from.
    memory_budget: Option<(u64, String)>,
    /// How long [`GpuContext::wait`] waits.
    timeout: Duration,
    /// The instance, where this context made it ([`GpuContext::new`]):
    /// for [`GpuContext::live_objects`].
    instance: Option<wgpu::Instance>,
}

/// The wgpu objects alive on a context's instance, as wgpu's hub counts
/// them (`Instance::generate_report`): what a long-running host checks
/// to see that frames leave nothing behind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LiveObjects {
    /// Buffers.
    pub buffers: usize,
    /// Textures.
    pub textures: usize,
    /// Bind groups.
    pub bind_groups: usize,
    /// Compute pipelines.
    pub compute_pipelines: usize,
    /// Shader modules.
    pub shader_modules: usize,
    /// Query sets (timestamps).
    pub query_sets: usize,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext").field("info", &self.info).field("features", &self.features).finish()
    }
}

/// Which limits a device is requested with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DeviceLimits {
    /// The adapter's own limits (past wgpu's 256 MiB default buffer cap).
    #[default]
    Adapter,
    /// wgpu's default limits, the WebGPU defaults: 8 storage buffers per
    /// shader stage, 128 MiB per storage binding, 256 MiB per buffer, 16 KiB
    /// of work-group memory, 256 invocations per work group, 65,535 work
    /// groups per dimension. What a browser or a default-limits host
    /// device gives; every pass fits them (docs/ROBUSTNESS.md section 4).
    Webgpu,
}

impl DeviceLimits {
    /// `adapter` or `webgpu`.
    pub fn name(self) -> &'static str {
        match self {
            DeviceLimits::Adapter => "adapter",
            DeviceLimits::Webgpu => "webgpu",
        }
    }

    /// Parses `adapter` or `webgpu` (surrounding blanks ignored).
    pub fn parse(text: &str) -> Result<Self, GpuError> {
        match text.trim() {
            "adapter" => Ok(DeviceLimits::Adapter),
            "webgpu" => Ok(DeviceLimits::Webgpu),
            other => Err(GpuError::Limits(format!("limits `{other}`: expected `adapter` or `webgpu`"))),
        }
    }

    /// `RAYORDER_LIMITS` when set and not empty, else [`DeviceLimits::Adapter`].
    pub fn from_env() -> Result<Self, GpuError> {
        match std::env::var("RAYORDER_LIMITS").ok().as_deref().map(str::trim) {
            None | Some("") => Ok(DeviceLimits::Adapter),
            Some(text) => Self::parse(text)
                .map_err(|_| GpuError::Limits(format!("RAYORDER_LIMITS={text}: expected `adapter` or `webgpu`"))),
        }
    }

    /// The limits to request of `adapter`.
    fn request(self, adapter: &wgpu::Adapter) -> wgpu::Limits {
        match self {
            DeviceLimits::Adapter => adapter.limits(),
            DeviceLimits::Webgpu => wgpu::Limits::default(),
        }
    }
}

impl GpuContext {
    /// Opens the first high-performance adapter of Vulkan, Metal or DX12
    /// (`WGPU_BACKEND` picks others, OpenGL included, at the user's risk:
    /// the sort passes are wrong on llvmpipe's GL; the related environment
    /// variables are honoured too),
    /// requesting the limits `RAYORDER_LIMITS` names ([`DeviceLimits::from_env`]:
    /// the adapter's own unless it says `webgpu`) and the optional features
    /// the adapter has.
    pub fn new() -> Result<Self, GpuError> {
        Self::with_limits(DeviceLimits::from_env()?)
    }

    /// [`GpuContext::new`] with the limits given (what `--limits` picks):
    /// [`DeviceLimits::Webgpu`] shows that every pass fits a browser's or
    /// a default-limits device.
    pub fn with_limits(limits: DeviceLimits) -> Result<Self, GpuError> {
        pollster::block_on(Self::new_async(limits))
    }

    async fn new_async(limits: DeviceLimits) -> Result<Self, GpuError> {
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        // Vulkan, Metal and DX12 only unless `WGPU_BACKEND` names a backend:
        // on a machine with no Vulkan driver, wgpu's default of every
        // backend picks OpenGL (llvmpipe's GL on Debian), where the sort and
        // scan passes do not match their CPU twins (checked in this repo's
        // tests on Mesa 22.3 llvmpipe GL). No adapter is the better answer
        // there: its error says how to install lavapipe.
        if std::env::var_os("WGPU_BACKEND").is_none() {
            descriptor.backends = wgpu::Backends::PRIMARY;
        }
        let instance = wgpu::Instance::new(descriptor);
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::from_env().unwrap_or(wgpu::PowerPreference::HighPerformance),
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let wanted =
            wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES | wgpu::Features::SUBGROUP;
        let required_features = adapter.features() & wanted;
        let required_limits = limits.request(&adapter);
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("rayorder"),
                required_features,
                required_limits: required_limits.clone(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await?;
        Ok(Self::from_device(device, queue, adapter.get_info()).with_instance(instance))
    }

    /// This context with the `instance` its device came from, so that
    /// [`GpuContext::live_objects`] can count (a host that made its own
    /// device passes its instance here).
    pub fn with_instance(mut self, instance: wgpu::Instance) -> Self {
        self.instance = Some(instance);
        self
    }

    /// The wgpu objects alive on this context's instance (every device of
    /// it, the host's included), or `None` when the context has no
    /// instance ([`GpuContext::from_device`] without
    /// [`GpuContext::with_instance`]) or the backend keeps no report.
    pub fn live_objects(&self) -> Option<LiveObjects> {
        let report = self.instance.as_ref()?.generate_report()?;
        let hub = report.hub_report();
        Some(LiveObjects {
            buffers: hub.buffers.num_kept_from_user,
            textures: hub.textures.num_kept_from_user,
            bind_groups: hub.bind_groups.num_kept_from_user,
            compute_pipelines: hub.compute_pipelines.num_kept_from_user,
            shader_modules: hub.shader_modules.num_kept_from_user,
            query_sets: hub.query_sets.num_kept_from_user,
        })
    }

    /// Wraps a device that a host application already has. The features
    /// and limits are read from the device, so passes use only what it
    /// enabled. `examples/host_device.rs` renders AO into the host's own
    /// buffer this way (`GpuRenderer::render_to_buffer`).
    ///
    /// ```no_run
    /// # async fn host() -> Result<(), Box<dyn std::error::Error>> {
    /// let instance = wgpu::Instance::default();
    /// let adapter = instance.request_adapter(&wgpu::RequestAdapterOptions::default()).await?;
    /// let (device, queue) = adapter.request_device(&wgpu::DeviceDescriptor::default()).await?;
    /// // The host keeps its handles; rayorder gets clones of them.
    /// let ctx = rayorder_gpu::GpuContext::from_device(device.clone(), queue.clone(), adapter.get_info())
    ///     .with_instance(instance);
    /// assert!(ctx.live_objects().is_some());
    /// # Ok(()) }
    /// ```
    ///
    /// This installs the device's lost callback (replacing any the host
    /// set): a lost device makes every later frame fail with
    /// [`GpuError::DeviceLost`] instead of hanging or reading garbage.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        let f = device.features();
        let features = GpuFeatures {
            timestamps: f.contains(wgpu::Features::TIMESTAMP_QUERY),
            timestamps_inside_passes: f.contains(wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES),
            subgroups: f.contains(wgpu::Features::SUBGROUP),
        };
        let limits = device.limits();
        let lost: Arc<Mutex<Option<String>>> = Arc::default();
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut l) = flag.lock() {
                l.get_or_insert_with(|| format!("{reason:?}: {message}"));
            }
        });
        // wgpu panics on an error outside an error scope unless a handler
        // is installed: record it instead, for `check_errors` to return.
        let uncaptured: Arc<Mutex<Option<String>>> = Arc::default();
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut u) = sink.lock() {
                u.get_or_insert_with(|| e.to_string());
            }
        }));
        let memory_budget = memory_budget_from_env().or_else(|| {
            // lavapipe (and any CPU adapter) allocates device memory from the host.
            (info.device_type == wgpu::DeviceType::Cpu)
                .then(host_memory_available)
                .flatten()
                .map(|b| (b, "the host's MemAvailable (a CPU adapter's memory is the host's)".to_string()))
        });
        let timeout = std::env::var("RAYORDER_GPU_TIMEOUT_S")
            .ok()
            .and_then(|s| s.trim().parse::<u64>().ok())
            .filter(|&s| s > 0)
            .map(Duration::from_secs)
            .unwrap_or(DEFAULT_TIMEOUT);
        GpuContext {
            device: Arc::new(device),
            queue: Arc::new(queue),
            info,
            limits,
            features,
            lost,
            uncaptured,
            memory_budget,
            timeout,
            instance: None,
        }
    }

    /// This context with a device memory budget of `bytes` for every frame
    /// (what `RAYORDER_GPU_MEMORY_MB` sets; tests use it to check the
    /// refusal of a frame larger than the device).
    pub fn with_memory_budget(mut self, bytes: u64, source: &str) -> Self {
        self.memory_budget = Some((bytes, source.to_string()));
        self
    }

    /// The device memory a frame may use, in bytes, and where the number
    /// comes from: `RAYORDER_GPU_MEMORY_MB`, else for a CPU adapter the
    /// host's available memory. `None`: unknown (wgpu reports no device
    /// memory size), and only wgpu's out-of-memory errors guard a frame.
    pub fn memory_budget(&self) -> Option<(u64, &str)> {
        self.memory_budget.as_ref().map(|(b, s)| (*b, s.as_str()))
    }

    /// The reason the device was lost, once it has been.
    pub fn lost(&self) -> Option<String> {
        self.lost.lock().ok().and_then(|l| l.clone())
    }

    /// [`GpuError::DeviceLost`] if the device is lost, else the first error
    /// that no error scope caught since the last call
    /// ([`GpuError::OutOfMemory`] when wgpu called it that, else
    /// [`GpuError::Device`]).
    pub fn check_errors(&self, during: &str) -> Result<(), GpuError> {
        self.check_lost(during)?;
        match self.uncaptured.lock().ok().and_then(|mut u| u.take()) {
            Some(message) if message.to_ascii_lowercase().contains("out of memory") => {
                Err(GpuError::OutOfMemory { during: during.into(), message })
            }
            Some(message) => Err(GpuError::Device { during: during.into(), message }),
            None => Ok(()),
        }
    }

    /// Records `message` as an error no scope caught, for the next
    /// [`GpuContext::check_errors`] to return (the first one is kept): how a
    /// record method that returns nothing reports a failure.
    pub(crate) fn defer_error(&self, message: String) {
        if let Ok(mut u) = self.uncaptured.lock() {
            u.get_or_insert(message);
        }
    }

    /// [`GpuError::DeviceLost`] during `during` if the device is lost.
    pub fn check_lost(&self, during: &str) -> Result<(), GpuError> {
        match self.lost() {
            Some(reason) => Err(GpuError::DeviceLost { during: during.into(), reason }),
            None => Ok(()),
        }
    }

    /// `name (driver, backend)`.
    pub fn adapter_description(&self) -> String {
        format!("{} ({} {}, {:?})", self.info.name, self.info.driver, self.info.driver_info, self.info.backend)
    }

    /// The adapter as a frame's report names it (`adapter`), and as a cost
    /// model of `--order auto` is tied to it
    /// ([`rayorder_core::auto::adapter_identity`]).
    pub fn adapter_report(&self) -> rayorder_core::report::AdapterReport {
        rayorder_core::report::AdapterReport {
            name: self.info.name.clone(),
            driver: format!("{} {}", self.info.driver, self.info.driver_info).trim().to_string(),
            backend: format!("{:?}", self.info.backend),
        }
    }

    /// The largest storage binding in bytes.
    pub fn max_binding_bytes(&self) -> u64 {
        self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size)
    }

    /// Waits for all submitted work, at most the timeout
    /// ([`DEFAULT_TIMEOUT`] or `RAYORDER_GPU_TIMEOUT_S`), turning a lost
    /// device into [`GpuError::DeviceLost`] and a hung one into
    /// [`GpuError::Timeout`].
    pub fn wait(&self) -> Result<(), GpuError> {
        self.check_lost("a wait for the GPU")?;
        let result = self.device.poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(self.timeout) });
        self.check_lost("a wait for the GPU")?;
        match result {
            Ok(_) => Ok(()),
            Err(wgpu::PollError::Timeout) => {
                Err(GpuError::Timeout { during: "submitted work".into(), seconds: self.timeout.as_secs() })
            }
            Err(e) => Err(GpuError::Device { during: "wait".into(), message: e.to_string() }),
        }
    }
}

/// `RAYORDER_GPU_MEMORY_MB`, when set to a positive whole number.
fn memory_budget_from_env() -> Option<(u64, String)> {
    let mb = std::env::var("RAYORDER_GPU_MEMORY_MB").ok()?.trim().parse::<u64>().ok().filter(|&m| m > 0)?;
    Some((mb.saturating_mul(1 << 20), "RAYORDER_GPU_MEMORY_MB".to_string()))
}

/// `MemAvailable` of `/proc/meminfo` in bytes (Linux; `None` elsewhere).
fn host_memory_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb.saturating_mul(1024))
}

/// For tests: the GPU context. Without an adapter a GPU test fails with
/// the set-up hint (a user running the README's test command on a machine
/// where the Vulkan driver did not install must not see GPU tests pass),
/// unless `RAYORDER_SKIP_GPU=1` is set, when this returns `None` and the
/// test skips, saying so on stderr. Under `CI` skipping is refused: GPU
/// tests must run there, on lavapipe.
#[doc(hidden)]
pub fn test_context() -> Option<GpuContext> {
    static CONTEXT: std::sync::OnceLock<Result<GpuContext, String>> = std::sync::OnceLock::new();
    let skip = std::env::var("RAYORDER_SKIP_GPU").is_ok_and(|v| v == "1");
    match CONTEXT.get_or_init(|| GpuContext::new().map_err(|e| e.to_string())) {
        Ok(ctx) => Some(ctx.clone()),
        Err(e) if std::env::var_os("CI").is_some() => panic!("CI is set and no GPU adapter is available: {e}"),
        Err(e) if skip => {
            eprintln!("skipping GPU test (RAYORDER_SKIP_GPU=1): {e}");
            None
        }
        Err(e) => panic!(
            "no GPU adapter for the GPU tests: {e}. Run scripts/setup (it installs Mesa's lavapipe), or set \
             RAYORDER_SKIP_GPU=1 to skip the GPU tests"
        ),
    }
}
