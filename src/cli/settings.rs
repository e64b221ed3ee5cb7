//! Every `FRE_*` setting fre has, read here once when a command starts and handed to the layer
//! it configures: no crate below the binary reads the environment. A bad value is refused
//! before any work, naming the variable. The shard a task runs is not a setting: a sweep reads
//! the batch system's variables (and `FRE_SHARD_COUNT`) through [`var`] when it looks for it.

use anyhow::{bail, Result};

use crate::cpu::SimdPath;
use crate::explore::limits::{choose_memory_limit, parse_size, MemoryLimit};
use crate::explore::run::SWEEP_CHUNK;
use crate::gpu::{GpuOptions, WorkgroupRequest};

/// A variable of the process's environment: the one way the binary reads it, for the settings
/// below and for the batch system's shard variables (`explore::shard::SHARD_ENV`, with
/// `FRE_SHARD_COUNT`), which a sweep reads only when it looks for its shard.
pub fn var(name: &str) -> Option<String> {
    std::env::var(name).ok()
}

/// The CPU backend's SIMD path: `auto` (the widest present) or avx512, avx2, sse2, neon.
pub const SIMD: &str = "FRE_SIMD";
/// The GPU adapter when `--adapter` is not given: part of its name.
pub const ADAPTER: &str = "FRE_ADAPTER";
/// The GPU kernel's workgroup size: a power of two within the adapter's limits.
pub const GPU_WORKGROUP: &str = "FRE_GPU_WORKGROUP";
/// The memory a study may use, in bytes or with K, M, G or T (powers of 1024); by default half
/// of the memory available.
pub const MEMORY_LIMIT: &str = "FRE_MEMORY_LIMIT";
/// The instances a sweep runs, writes and journals together (`explore::run::SWEEP_CHUNK` by
/// default); it changes no result.
pub const SWEEP_CHUNK_SIZE: &str = "FRE_SWEEP_CHUNK";

/// Every variable.
#[cfg(test)]
const VARIABLES: &[&str] = &[SIMD, ADAPTER, GPU_WORKGROUP, MEMORY_LIMIT, SWEEP_CHUNK_SIZE];

/// The settings the variables give, checked.
#[derive(Debug, Default)]
pub struct Settings {
    /// `FRE_SIMD`: `None` when unset, empty or `auto`.
    pub simd: Option<SimdPath>,
    /// `FRE_ADAPTER`, and `FRE_GPU_WORKGROUP`.
    pub gpu: GpuOptions,
    /// `FRE_MEMORY_LIMIT`.
    pub memory_limit: Option<MemoryLimit>,
    /// `FRE_SWEEP_CHUNK`, else the default.
    pub sweep_chunk: usize,
}

impl Settings {
    /// The settings `var` gives (the process's environment: [`var`]), each value
    /// checked; an empty value is an unset one.
    pub fn read(var: impl Fn(&str) -> Option<String>) -> Result<Settings> {
        let get = |name: &str| var(name).filter(|s| !s.trim().is_empty());
        let simd = match get(SIMD) {
            Some(v) if v != "auto" => Some(SimdPath::parse(&v, SIMD)?),
            _ => None,
        };
        let workgroup = match get(GPU_WORKGROUP) {
            None => None,
            Some(v) => {
                let origin = format!("{}={v}", GPU_WORKGROUP);
                match v.trim().parse::<u32>() {
                    Ok(size) => Some(WorkgroupRequest { size, origin }),
                    Err(_) => bail!("{origin}: not a whole number"),
                }
            }
        };
        let memory_limit = match get(MEMORY_LIMIT) {
            None => None,
            Some(text) => {
                let source = format!("{}={text}", MEMORY_LIMIT);
                let Some(bytes) = parse_size(&text) else {
                    bail!("{source}: not a size (bytes, or a number with K, M, G or T)");
                };
                Some(MemoryLimit { bytes, source })
            }
        };
        let sweep_chunk = match get(SWEEP_CHUNK_SIZE) {
            None => SWEEP_CHUNK,
            Some(text) => match text.trim().parse::<usize>() {
                Ok(n) if n >= 1 => n,
                _ => bail!(
                    "{}={text}: not a whole number of instances ≥ 1",
                    SWEEP_CHUNK_SIZE
                ),
            },
        };
        Ok(Settings {
            simd,
            gpu: GpuOptions {
                adapter: get(ADAPTER),
                workgroup,
            },
            memory_limit,
            sweep_chunk,
        })
    }

    /// Hands the process-wide settings to their layers: the CPU's SIMD path and the memory a
    /// study may use. The GPU's and the sweep's travel with the command.
    pub fn install(&self) {
        SimdPath::choose(self.simd);
        let how = format!("set {} to change", MEMORY_LIMIT);
        choose_memory_limit(self.memory_limit.clone(), &how);
    }

    /// The GPU options of a command: `--adapter` (or `--adapter-index`) over `FRE_ADAPTER`.
    pub fn gpu_options(&self, adapter_flag: Option<String>) -> GpuOptions {
        GpuOptions {
            adapter: adapter_flag.or_else(|| self.gpu.adapter.clone()),
            workgroup: self.gpu.workgroup.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(pairs: &[(&str, &str)]) -> Result<Settings> {
        Settings::read(|name| {
            pairs
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn unset_or_empty_variables_give_the_defaults() {
        for env in [vec![], VARIABLES.iter().map(|&v| (v, "")).collect()] {
            let s = read(&env).unwrap();
            assert_eq!(s.simd, None);
            assert_eq!(s.gpu, GpuOptions::default());
            assert!(s.memory_limit.is_none());
            assert_eq!(s.sweep_chunk, SWEEP_CHUNK);
        }
        assert_eq!(read(&[("FRE_SIMD", "auto")]).unwrap().simd, None);
    }

    #[test]
    fn each_variable_sets_its_layer_s_value() {
        let s = read(&[
            ("FRE_SIMD", SimdPath::Portable.name()),
            ("FRE_ADAPTER", "llvmpipe"),
            ("FRE_GPU_WORKGROUP", "64"),
            ("FRE_MEMORY_LIMIT", "2M"),
            ("FRE_SWEEP_CHUNK", "7"),
        ])
        .unwrap();
        assert_eq!(s.simd, Some(SimdPath::Portable));
        assert_eq!(s.gpu.adapter.as_deref(), Some("llvmpipe"));
        assert_eq!(s.gpu.workgroup.as_ref().map(|w| w.size), Some(64));
        assert_eq!(s.memory_limit.as_ref().map(|m| m.bytes), Some(2 << 20));
        assert_eq!(s.sweep_chunk, 7);
        // The flag wins over the variable.
        assert_eq!(
            s.gpu_options(Some("#1".into())).adapter.as_deref(),
            Some("#1")
        );
        assert_eq!(s.gpu_options(None).adapter.as_deref(), Some("llvmpipe"));
    }

    #[test]
    fn a_bad_value_is_refused_naming_the_variable() {
        for (name, value, why) in [
            ("FRE_SIMD", "avx9", "not a SIMD path"),
            ("FRE_GPU_WORKGROUP", "lots", "not a whole number"),
            ("FRE_MEMORY_LIMIT", "lots", "not a size"),
            ("FRE_SWEEP_CHUNK", "0", "not a whole number of instances"),
        ] {
            let e = read(&[(name, value)]).unwrap_err().to_string();
            assert!(
                e.contains(&format!("{name}={value}")) && e.contains(why),
                "{e}"
            );
        }
    }
}
