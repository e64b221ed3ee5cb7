//! Host side of `shaders/engine.wgsl`: one pipeline per chamber count (built on first use and
//! cached), the structure-of-arrays buffers of one batch of instances, and the dispatch loop
//! over ranges of steps.
//!
//! Batching never changes a result: the state and the sums cross dispatches through storage
//! buffers bit for bit, and every instance takes the same steps whatever the batching
//! (`tests/gpu/gpu_backend.rs` forces tiny batches and few steps per dispatch and compares with one batch).

use std::collections::BTreeMap;
use std::mem::size_of;
use std::num::NonZeroU64;
use std::sync::Mutex;

use super::context::GpuContext;
use super::error::GpuError;
use super::layout::{
    from_soa, to_soa, GpuAccum, GpuDispatch, GpuLater, GpuParams, GpuState, MAX_LATER,
};
use fre_model::batches::{batches_by, in_input_order};
use fre_model::{Params, Precision, SummaryRecord};

/// The kernel's source (`shaders/engine.wgsl`, at the top of the repository, where a reader of
/// the project looks for its shaders).
pub const ENGINE_WGSL: &str = include_str!("../../../shaders/engine.wgsl");

/// The shader as compiled for `n_chambers` chambers and `workgroup_size` invocations per
/// workgroup: the host's constants and accessors (`wgsl_prelude`), then `engine.wgsl`.
pub fn engine_source(n_chambers: u32, workgroup_size: u32) -> String {
    format!(
        "{}{ENGINE_WGSL}",
        super::layout::wgsl_prelude(n_chambers, workgroup_size)
    )
}

/// Invocations per workgroup where the adapter allows it: 64 is a multiple of every vendor's
/// SIMD width (32 on NVIDIA, 32 or 64 on AMD, 8–32 on Intel), small enough that a few
/// thousand instances still fill a data-centre GPU's ~100 multiprocessors, and the size
/// DiffEqGPU's ensemble kernels launch with. A [`WorkgroupRequest`] overrides it (the binary's
/// `FRE_GPU_WORKGROUP`; `scripts/gpu-bench.sh` times each size).
pub const WORKGROUP_SIZE: u32 = 64;

/// A workgroup size asked for (rather than the default), with where it was asked, for the error
/// when the adapter cannot take it (the `fre` binary's `FRE_GPU_WORKGROUP=64`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WorkgroupRequest {
    pub size: u32,
    pub origin: String,
}

/// The workgroup size for this adapter: `requested` (refused unless a power of two within the
/// adapter's limits), else [`WORKGROUP_SIZE`] capped by the limits.
pub fn workgroup_size(
    limits: &wgpu::Limits,
    requested: Option<&WorkgroupRequest>,
) -> Result<u32, GpuError> {
    let most = limits
        .max_compute_workgroup_size_x
        .min(limits.max_compute_invocations_per_workgroup);
    match requested {
        Some(r) if r.size.is_power_of_two() && r.size <= most => Ok(r.size),
        Some(r) => Err(GpuError::Validation {
            context: r.origin.clone(),
            message: format!("give a power of two from 1 to {most} (this adapter's limit)"),
        }),
        None => Ok(WORKGROUP_SIZE.min(most)),
    }
}

/// Upper bound on the instance-steps of one dispatch. At ~10^10 instance-steps/s (a data-centre
/// GPU) a dispatch lasts ~10 ms; on a software rasteriser ~1 s; either way far from the 2 s
/// watchdog a desktop display driver puts on a single submission.
pub const INSTANCE_STEPS_PER_DISPATCH: u64 = 1 << 27;
/// Upper bound on the loop iterations one invocation may run in one dispatch. Mesa's llvmpipe
/// (the lavapipe Vulkan driver CI runs on) silently leaves a shader's loops after 65 535
/// iterations in total, to guard against infinite loops; one step runs at most 5·N + 3 (the
/// chamber passes and the finiteness check), plus one per later horizon in a continued run
/// (and their fold every 256 steps, within the margin), so the steps per dispatch are capped
/// to stay under it, with a margin.
pub const MAX_LOOP_ITERATIONS_PER_DISPATCH: u32 = 60_000;

/// Steps one dispatch may take for instances of `n_chambers` chambers summing `later` later
/// horizons' windows.
pub fn max_steps_per_dispatch(n_chambers: u32, later: usize) -> u32 {
    MAX_LOOP_ITERATIONS_PER_DISPATCH / (5 * n_chambers + 3 + later.min(MAX_LATER) as u32)
}

/// Upper bound on the instances resident at once, so that host memory for the read-back stays
/// bounded (~0.5 GB) whatever the grid.
pub const MAX_INSTANCES_PER_BATCH: usize = 1 << 19;

/// How a run is cut into pieces; `Default` picks the sizes from the adapter's limits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Batching {
    /// Instances per batch; `None`: as many as the limits allow.
    pub instances: Option<usize>,
    /// Steps per dispatch; `None`: from [`INSTANCE_STEPS_PER_DISPATCH`].
    pub steps: Option<u32>,
}

/// The engine kernel: one compute pipeline per chamber count, compiled on first use.
pub struct EngineKernel {
    pipelines: Mutex<BTreeMap<u32, wgpu::ComputePipeline>>,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    /// Invocations per workgroup, the same for every pipeline ([`workgroup_size`]).
    pub workgroup_size: u32,
}

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl EngineKernel {
    /// The bind group layout and the workgroup size; the default kernel (the paper's six
    /// chambers) is compiled at once, so that a broken shader fails here.
    pub fn new(ctx: &GpuContext, workgroup: Option<&WorkgroupRequest>) -> Result<Self, GpuError> {
        let device = &ctx.device;
        let workgroup_size = workgroup_size(&ctx.limits, workgroup)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("engine bind group layout"),
            entries: &[
                storage_entry(0, true),
                storage_entry(1, false),
                storage_entry(2, false),
                storage_entry(4, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: NonZeroU64::new(size_of::<GpuDispatch>() as u64),
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("engine pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let kernel = EngineKernel {
            pipelines: Mutex::new(BTreeMap::new()),
            layout,
            pipeline_layout,
            workgroup_size,
        };
        kernel.pipeline(ctx, 6)?;
        Ok(kernel)
    }

    /// The pipeline of the kernel for `n_chambers` chambers, compiled on first use.
    pub(crate) fn pipeline(
        &self,
        ctx: &GpuContext,
        n_chambers: u32,
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        let mut cache = self.pipelines.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = cache.get(&n_chambers) {
            return Ok(p.clone());
        }
        let device = &ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("engine.wgsl"),
            source: wgpu::ShaderSource::Wgsl(engine_source(n_chambers, self.workgroup_size).into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("engine pipeline"),
            layout: Some(&self.pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation {
                context: format!("the engine kernel for {n_chambers} chambers"),
                message: e.to_string(),
            });
        }
        cache.insert(n_chambers, pipeline.clone());
        Ok(pipeline)
    }

    /// The chamber counts whose kernels are compiled so far.
    pub fn compiled(&self) -> Vec<u32> {
        let cache = self.pipelines.lock().unwrap_or_else(|e| e.into_inner());
        cache.keys().copied().collect()
    }

    /// Runs `params` (any shapes, any count) to their horizons; records in input order.
    pub fn run(
        &self,
        ctx: &GpuContext,
        params: &[Params],
        batching: Batching,
    ) -> Result<Vec<SummaryRecord>, GpuError> {
        let per_batch = instances_per_batch(ctx, batching, self.workgroup_size)?;
        // Each chamber count runs on its own kernel: batches of one count, in order.
        let batches = batches_by(params, |p| p.n_chambers, per_batch);
        let mut done = Vec::with_capacity(batches.len());
        for (index, batch) in batches.into_iter().enumerate() {
            if fre_model::interrupt::requested() {
                return Err(GpuError::Interrupted);
            }
            let group: Vec<Params> = batch.iter().map(|&i| params[i].clone()).collect();
            let pipeline = self.pipeline(ctx, group[0].n_chambers)?;
            let records = self.run_batch(ctx, &pipeline, &group, batching, index)?;
            done.push((batch, records));
        }
        Ok(in_input_order(params.len(), done))
    }

    fn run_batch(
        &self,
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        params: &[Params],
        batching: Batching,
        batch_index: usize,
    ) -> Result<Vec<SummaryRecord>, GpuError> {
        let states: Vec<GpuState> = params.iter().map(GpuState::initial).collect();
        let resident = Resident {
            params: params.iter().map(GpuParams::new).collect(),
            accums: states.iter().map(GpuAccum::initial).collect(),
            states,
            later: Vec::new(),
            later_count: 0,
        };
        let n_steps = params.iter().map(|p| p.n_steps()).max().unwrap_or(0);
        let context = format!(
            "in instance batch {batch_index} ({} instances)",
            params.len()
        );
        let done = self.advance(ctx, pipeline, resident, 0..n_steps, batching, &context)?;
        Ok(params
            .iter()
            .zip(done.states.iter().zip(&done.accums))
            .map(|(p, (s, a))| {
                SummaryRecord::from_totals(p, Precision::F32, &a.totals(s, p.n_chambers as usize))
            })
            .collect())
    }

    /// Steps every instance of `resident` (one chamber count, `pipeline`'s) through the steps
    /// `steps` (each instance stops earlier at its own `n_steps` or where it goes non-finite),
    /// in dispatches of at most the steps the batching and the loop limit allow, summing the
    /// later horizons' windows where `resident.later` is not empty; returns what the GPU
    /// holds after them. `context` names the batch in errors.
    pub(crate) fn advance(
        &self,
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        resident: Resident,
        steps: std::ops::Range<u32>,
        batching: Batching,
        context: &str,
    ) -> Result<Resident, GpuError> {
        let device = &ctx.device;
        let count = resident.states.len();
        let later_count = resident.later_count;
        let most_chambers = resident
            .params
            .iter()
            .map(|p| p.n_chambers)
            .max()
            .unwrap_or(1);
        let span = steps.end.saturating_sub(steps.start);
        let by_time =
            (INSTANCE_STEPS_PER_DISPATCH / count.max(1) as u64).clamp(1, span.max(1) as u64) as u32;
        let steps_per_dispatch = batching
            .steps
            .unwrap_or(by_time)
            .clamp(1, max_steps_per_dispatch(most_chambers, later_count));

        // Upload: parameters, states and sums, and one uniform slot per dispatch.
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let params_buf = storage_buffer(
            ctx,
            "engine params",
            bytemuck::cast_slice(&to_soa(&resident.params)),
            false,
        );
        let state_buf = storage_buffer(
            ctx,
            "engine states",
            bytemuck::cast_slice(&to_soa(&resident.states)),
            true,
        );
        let accum_buf = storage_buffer(
            ctx,
            "engine accums",
            bytemuck::cast_slice(&to_soa(&resident.accums)),
            true,
        );
        // Outside a continued run the kernel never touches the later sums: one word stands in.
        let later_words = if later_count > 0 {
            to_soa(&resident.later)
        } else {
            vec![0]
        };
        let later_buf = storage_buffer(
            ctx,
            "engine later sums",
            bytemuck::cast_slice(&later_words),
            true,
        );
        let align = ctx
            .limits
            .min_uniform_buffer_offset_alignment
            .max(size_of::<GpuDispatch>() as u32) as u64;
        let dispatches = span.div_ceil(steps_per_dispatch).max(1);
        let mut uniform = vec![0u8; (dispatches as u64 * align) as usize];
        for d in 0..dispatches {
            let first_step = steps.start + d * steps_per_dispatch;
            let c = GpuDispatch {
                first_step,
                step_count: steps_per_dispatch.min(steps.end.saturating_sub(first_step)),
                instance_count: count as u32,
                later_count: later_count as u32,
            };
            let at = (d as u64 * align) as usize;
            uniform[at..at + size_of::<GpuDispatch>()].copy_from_slice(bytemuck::bytes_of(&c));
        }
        let dispatch_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("engine dispatches"),
            size: uniform.len() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue.write_buffer(&dispatch_buf, 0, &uniform);
        let state_read = readback_buffer(ctx, "engine states read-back", state_buf.size());
        let accum_read = readback_buffer(ctx, "engine accums read-back", accum_buf.size());
        let later_read = readback_buffer(ctx, "engine later read-back", later_buf.size());
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("engine bind group"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: state_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: accum_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &dispatch_buf,
                        offset: 0,
                        size: NonZeroU64::new(size_of::<GpuDispatch>() as u64),
                    }),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: later_buf.as_entire_binding(),
                },
            ],
        });

        // One compute pass per submission keeps every submission short (see
        // INSTANCE_STEPS_PER_DISPATCH); the dispatches of a batch follow one another.
        let workgroups = (count as u32).div_ceil(self.workgroup_size);
        // An interrupted caller (fre_model::interrupt) stops between dispatches; the error
        // scopes are popped first, as every batch leaves them.
        let interrupt = fre_model::interrupt::current();
        let mut interrupted = false;
        for d in 0..dispatches {
            if fre_model::interrupt::is_set(&interrupt) {
                interrupted = true;
                break;
            }
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("engine steps"),
            });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("engine pass"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, Some(&bind_group), &[(d as u64 * align) as u32]);
                pass.dispatch_workgroups(workgroups, 1, 1);
            }
            if d + 1 == dispatches {
                encoder.copy_buffer_to_buffer(&state_buf, 0, &state_read, 0, state_buf.size());
                encoder.copy_buffer_to_buffer(&accum_buf, 0, &accum_read, 0, accum_buf.size());
                if later_count > 0 {
                    encoder.copy_buffer_to_buffer(&later_buf, 0, &later_read, 0, later_buf.size());
                }
            }
            ctx.queue.submit(Some(encoder.finish()));
            device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| GpuError::DeviceLost {
                    context: context.to_string(),
                    message: e.to_string(),
                })?;
            ctx.check_lost(context)?;
        }
        if let Some(e) = pollster::block_on(validation.pop()) {
            return Err(GpuError::Validation {
                context: context.to_string(),
                message: e.to_string(),
            });
        }
        if let Some(e) = pollster::block_on(oom.pop()) {
            return Err(GpuError::OutOfMemory {
                context: context.to_string(),
                message: e.to_string(),
            });
        }
        if interrupted {
            return Err(GpuError::Interrupted);
        }

        Ok(Resident {
            params: resident.params,
            states: from_soa(&read_back::<u32>(ctx, &state_read, context)?, count),
            accums: from_soa(&read_back::<u32>(ctx, &accum_read, context)?, count),
            later: if later_count > 0 {
                from_soa(&read_back::<u32>(ctx, &later_read, context)?, count)
            } else {
                Vec::new()
            },
            later_count,
        })
    }
}

/// What a batch holds on the GPU between dispatches, on the host: each instance's parameters,
/// state and sums, and (in a continued run) its later horizons' sums.
pub(crate) struct Resident {
    pub params: Vec<GpuParams>,
    pub states: Vec<GpuState>,
    pub accums: Vec<GpuAccum>,
    /// Empty outside a continued run.
    pub later: Vec<GpuLater>,
    /// The slots of `later` in use (0 outside a continued run), the same for every instance.
    pub later_count: usize,
}

/// The most instances one batch may hold on this adapter.
pub(crate) fn instances_per_batch(
    ctx: &GpuContext,
    batching: Batching,
    workgroup_size: u32,
) -> Result<usize, GpuError> {
    let largest = size_of::<GpuAccum>()
        .max(size_of::<GpuState>())
        .max(size_of::<GpuLater>())
        .max(size_of::<GpuParams>()) as u64;
    let limit = ctx
        .limits
        .max_storage_buffer_binding_size
        .min(ctx.limits.max_buffer_size);
    if largest > limit {
        return Err(GpuError::TooLarge {
            adapter: ctx.adapter_name(),
            needed: largest,
            limit,
        });
    }
    let by_buffer = (limit / largest) as usize;
    let by_dispatch =
        ctx.limits.max_compute_workgroups_per_dimension as usize * workgroup_size as usize;
    let fit = by_buffer.min(by_dispatch).min(MAX_INSTANCES_PER_BATCH);
    Ok(batching.instances.map_or(fit, |n| n.clamp(1, fit)))
}

fn storage_buffer(ctx: &GpuContext, label: &str, contents: &[u8], read_back: bool) -> wgpu::Buffer {
    let mut usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
    if read_back {
        usage |= wgpu::BufferUsages::COPY_SRC;
    }
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: contents.len() as u64,
        usage,
        mapped_at_creation: false,
    });
    ctx.queue.write_buffer(&buffer, 0, contents);
    buffer
}

fn readback_buffer(ctx: &GpuContext, label: &str, size: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn read_back<T: bytemuck::Pod>(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    context: &str,
) -> Result<Vec<T>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    let err = |message: String| GpuError::Readback {
        context: context.to_string(),
        message,
    };
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| err(e.to_string()))?;
    ctx.check_lost(context)?;
    rx.recv()
        .map_err(|e| err(e.to_string()))?
        .map_err(|e| err(e.to_string()))?;
    let data = {
        let view = buffer
            .slice(..)
            .get_mapped_range()
            .map_err(|e| err(e.to_string()))?;
        bytemuck::pod_collect_to_vec(&view)
    };
    buffer.unmap();
    Ok(data)
}
