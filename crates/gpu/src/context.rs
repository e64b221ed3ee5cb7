//! Adapter and device selection: built once, reused for every run.

use std::sync::{Arc, Mutex};

use super::error::GpuError;

/// A device and its queue on the chosen adapter, with what we learnt about it.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    /// Set by the device-lost callback; checked after every wait.
    pub lost: Arc<Mutex<Option<String>>>,
}

/// The wgpu instance fre enumerates adapters from: the primary APIs (Vulkan, Metal, DX12),
/// which compute runs on; OpenGL only when `WGPU_BACKEND` asks for it (probing it starts
/// EGL/Wayland and prints warnings on headless machines).
fn new_instance() -> wgpu::Instance {
    let desc = wgpu::InstanceDescriptor {
        backends: wgpu::Backends::PRIMARY,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    };
    wgpu::Instance::new(desc.with_env())
}

/// Ranks adapters: a real GPU before a software one.
fn preference(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

/// "NAME (type, backend)": how adapters are shown to users.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.device_type, info.backend)
}

impl GpuContext {
    /// Opens a device on the adapter whose name contains `wanted` (case-insensitive), on the
    /// N-th adapter in preference order when `wanted` is `#N`, or on the most capable adapter
    /// when `wanted` is `None`.
    pub fn new(wanted: Option<&str>) -> Result<Self, GpuError> {
        pollster::block_on(Self::new_async(wanted))
    }

    async fn new_async(wanted: Option<&str>) -> Result<Self, GpuError> {
        let instance = new_instance();
        let mut adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
        if adapters.is_empty() {
            return Err(GpuError::NoAdapter {
                hint: String::new(),
            });
        }
        let wanted = wanted.filter(|s| !s.is_empty()).map(str::to_string);
        let index = wanted
            .as_deref()
            .and_then(|w| w.strip_prefix('#'))
            .and_then(|n| n.parse::<usize>().ok());
        let adapter = match &wanted {
            // "#N": the N-th adapter in preference order (discrete GPUs first, each kind in the
            // system's order): one process per GPU on a multi-GPU node (`--adapter-index`).
            Some(name) if index.is_some() => {
                let n = index.unwrap_or(0);
                adapters.sort_by_key(|a| preference(a.get_info().device_type));
                if n >= adapters.len() {
                    return Err(GpuError::AdapterNotFound {
                        wanted: name.clone(),
                        available: adapters
                            .iter()
                            .enumerate()
                            .map(|(i, a)| format!("#{i} {}", describe(&a.get_info())))
                            .collect::<Vec<_>>()
                            .join("; "),
                    });
                }
                adapters.swap_remove(n)
            }
            Some(name) => {
                let needle = name.to_lowercase();
                let available = adapters
                    .iter()
                    .map(|a| describe(&a.get_info()))
                    .collect::<Vec<_>>()
                    .join("; ");
                let pos = adapters
                    .iter()
                    .position(|a| a.get_info().name.to_lowercase().contains(&needle))
                    .ok_or(GpuError::AdapterNotFound {
                        wanted: name.clone(),
                        available,
                    })?;
                adapters.swap_remove(pos)
            }
            None => {
                adapters.sort_by_key(|a| preference(a.get_info().device_type));
                adapters.remove(0)
            }
        };
        let info = adapter.get_info();
        // Ask for the adapter's own buffer limits (the defaults are WebGPU's 128/256 MiB), so
        // that big grids need fewer batches.
        let supported = adapter.limits();
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: supported.max_storage_buffer_binding_size,
            max_buffer_size: supported.max_buffer_size,
            max_compute_workgroups_per_dimension: supported.max_compute_workgroups_per_dimension,
            max_storage_buffers_per_shader_stage: supported
                .max_storage_buffers_per_shader_stage
                .max(3),
            ..wgpu::Limits::downlevel_defaults().using_resolution(supported.clone())
        };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("fre device"),
                required_limits: limits.clone(),
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::RequestDevice {
                adapter: describe(&info),
                message: e.to_string(),
            })?;
        let lost = Arc::new(Mutex::new(None));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut slot) = flag.lock() {
                *slot = Some(format!("{reason:?}: {message}"));
            }
        });
        let limits = device.limits();
        Ok(GpuContext {
            device,
            queue,
            info,
            limits,
            lost,
        })
    }

    /// The adapter, as shown to users.
    pub fn adapter_name(&self) -> String {
        describe(&self.info)
    }

    /// Err if the device was lost since the last check.
    pub fn check_lost(&self, context: &str) -> Result<(), GpuError> {
        match self.lost.lock().ok().and_then(|s| s.clone()) {
            Some(message) => Err(GpuError::DeviceLost {
                context: context.to_string(),
                message,
            }),
            None => Ok(()),
        }
    }
}

/// Every adapter this machine offers, described, and whether it is hardware (not a software
/// rasteriser such as Mesa's lavapipe, which `--backend auto` passes over for the CPU path).
pub fn list_adapters() -> Vec<(String, bool)> {
    let instance = new_instance();
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
        .iter()
        .map(|a| {
            let info = a.get_info();
            (describe(&info), info.device_type != wgpu::DeviceType::Cpu)
        })
        .collect()
}
