//! The GPU device: instance, adapter, device and queue, with the adapter's
//! limits and the optional features this project uses.

use std::sync::Arc;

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
    /// A GPU operation failed (validation, out of memory, device lost).
    #[error("GPU error during {during}: {message}")]
    Device {
        /// What was running.
        during: String,
        /// What wgpu said.
        message: String,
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
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext").field("info", &self.info).field("features", &self.features).finish()
    }
}

impl GpuContext {
    /// Opens the first high-performance adapter (any backend; the
    /// `WGPU_BACKEND` and related environment variables are honoured),
    /// requesting its own limits (past wgpu's 256 MiB default buffer cap)
    /// and the optional features it has.
    pub fn new() -> Result<Self, GpuError> {
        pollster::block_on(Self::new_async())
    }

    async fn new_async() -> Result<Self, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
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
        let required_limits = adapter.limits();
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
        Ok(Self::from_device(device, queue, adapter.get_info()))
    }

    /// Wraps a device that a host application already has. The features
    /// and limits are read from the device, so passes use only what it
    /// enabled.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Self {
        let f = device.features();
        let features = GpuFeatures {
            timestamps: f.contains(wgpu::Features::TIMESTAMP_QUERY),
            timestamps_inside_passes: f.contains(wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES),
            subgroups: f.contains(wgpu::Features::SUBGROUP),
        };
        let limits = device.limits();
        GpuContext { device: Arc::new(device), queue: Arc::new(queue), info, limits, features }
    }

    /// `name (driver, backend)`.
    pub fn adapter_description(&self) -> String {
        format!("{} ({} {}, {:?})", self.info.name, self.info.driver, self.info.driver_info, self.info.backend)
    }

    /// The largest storage binding in bytes.
    pub fn max_binding_bytes(&self) -> u64 {
        self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size)
    }

    /// Waits for all submitted work, turning a lost device into an error.
    pub fn wait(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::Device { during: "wait".into(), message: e.to_string() })
    }
}

/// For tests: the GPU context, or `None` to skip when no adapter exists
/// and the `CI` environment variable is unset. Under CI a missing adapter
/// is a failure (GPU tests must run there, on lavapipe), so this panics.
#[doc(hidden)]
pub fn test_context() -> Option<GpuContext> {
    static CONTEXT: std::sync::OnceLock<Result<GpuContext, String>> = std::sync::OnceLock::new();
    match CONTEXT.get_or_init(|| GpuContext::new().map_err(|e| e.to_string())) {
        Ok(ctx) => Some(ctx.clone()),
        Err(e) if std::env::var_os("CI").is_some() => panic!("CI is set and no GPU adapter is available: {e}"),
        Err(e) => {
            eprintln!("skipping GPU test: {e}");
            None
        }
    }
}
