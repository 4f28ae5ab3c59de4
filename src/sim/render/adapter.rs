//! Adapter choice: a real GPU where there is one, else the CPU fallback
//! (Mesa llvmpipe through wgpu's GL backend, or lavapipe through Vulkan
//! where `mesa-vulkan-drivers` is installed).
//!
//! wgpu's environment overrides are honoured: `WGPU_BACKEND` (for example
//! `gl` or `vulkan`) limits the backends searched, `WGPU_ADAPTER_NAME`
//! picks by a substring of the adapter's name, and `WGPU_POWER_PREF`
//! (`high` or `low`) orders discrete before integrated GPUs or the reverse.

use super::error::RenderError;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Which kind of adapter the renderer prefers when several are present.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum AdapterPreference {
    /// A real GPU (discrete, then integrated, then virtual), else the CPU
    /// fallback. The default.
    #[default]
    Auto,
    /// The CPU fallback (llvmpipe, lavapipe) even where a GPU is present:
    /// the reference look of the golden images.
    Cpu,
}

/// The adapter a [`super::Renderer`] draws with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterSummary {
    /// The adapter's name, for example `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub name: String,
    /// The backend: `Vulkan`, `Gl`, `Metal` or `Dx12`.
    pub backend: String,
    /// The kind of device: `DiscreteGpu`, `IntegratedGpu`, `VirtualGpu`,
    /// `Cpu` or `Other`.
    pub device_type: String,
    /// The driver and its version, where the backend reports them.
    pub driver: String,
    /// Whether this is a software rasteriser on the CPU.
    pub is_cpu: bool,
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({}, {}", self.name, self.backend, self.device_type)?;
        if !self.driver.is_empty() {
            write!(f, ", {}", self.driver)?;
        }
        write!(f, ")")
    }
}

impl AdapterSummary {
    pub(crate) fn of(info: &wgpu::AdapterInfo) -> Self {
        let driver = [info.driver.as_str(), info.driver_info.as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" ");
        Self {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver,
            is_cpu: is_cpu(info),
        }
    }
}

/// Mesa's software rasterisers report themselves as CPU on Vulkan but as
/// "Other" on GL, so the name is checked too.
fn is_cpu(info: &wgpu::AdapterInfo) -> bool {
    let name = info.name.to_lowercase();
    info.device_type == wgpu::DeviceType::Cpu
        || ["llvmpipe", "lavapipe", "softpipe", "swiftshader"]
            .iter()
            .any(|s| name.contains(s))
}

/// Rank of an adapter under a preference: lower is better.
fn rank(
    device_type: wgpu::DeviceType,
    cpu: bool,
    preference: AdapterPreference,
    power: wgpu::PowerPreference,
) -> u32 {
    use wgpu::DeviceType as D;
    let low_power = power == wgpu::PowerPreference::LowPower;
    let gpu_rank = match device_type {
        D::DiscreteGpu => u32::from(low_power),
        D::IntegratedGpu => u32::from(!low_power),
        D::VirtualGpu => 2,
        D::Other => 3,
        D::Cpu => 4,
    };
    match (preference, cpu) {
        (AdapterPreference::Auto, false) => gpu_rank,
        (AdapterPreference::Auto, true) => 10,
        (AdapterPreference::Cpu, true) => 0,
        (AdapterPreference::Cpu, false) => 10 + gpu_rank,
    }
}

/// Backends before others at equal rank: Vulkan (lavapipe is faster and
/// more complete than GL on llvmpipe), then the native APIs, then GL.
fn backend_order(backend: wgpu::Backend) -> u32 {
    match backend {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Metal | wgpu::Backend::Dx12 => 1,
        wgpu::Backend::Gl => 2,
        _ => 3,
    }
}

/// Picks the adapter for `preference` among those `instance` finds.
pub(crate) async fn choose(
    instance: &wgpu::Instance,
    backends: wgpu::Backends,
    preference: AdapterPreference,
    name_filter: Option<&str>,
) -> Result<wgpu::Adapter, RenderError> {
    let env_name = std::env::var("WGPU_ADAPTER_NAME").ok();
    let wanted = env_name.as_deref().or(name_filter).map(str::to_lowercase);
    let power = wgpu::PowerPreference::from_env().unwrap_or_default();
    let mut adapters = instance.enumerate_adapters(backends).await;
    let found: Vec<String> = adapters
        .iter()
        .map(|a| AdapterSummary::of(&a.get_info()).to_string())
        .collect();
    if let Some(wanted) = &wanted {
        adapters.retain(|a| a.get_info().name.to_lowercase().contains(wanted));
    }
    adapters.sort_by_key(|a| {
        let info = a.get_info();
        (
            rank(info.device_type, is_cpu(&info), preference, power),
            backend_order(info.backend),
        )
    });
    adapters.into_iter().next().ok_or_else(|| {
        let remedy = match (&wanted, found.is_empty()) {
            (Some(w), false) => format!(
                "none of the adapters found ({}) has a name containing {w:?}; \
                 unset WGPU_ADAPTER_NAME or fix RenderConfig::adapter_name",
                found.join("; ")
            ),
            _ => format!(
                "searched backends {backends:?}; install a GPU driver, or the CPU \
                 fallback: `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` \
                 (llvmpipe through GL) or `apt-get install mesa-vulkan-drivers` \
                 (lavapipe through Vulkan), and check WGPU_BACKEND"
            ),
        };
        RenderError::NoAdapter { remedy }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::{DeviceType as D, PowerPreference as P};

    #[test]
    fn auto_prefers_any_gpu_over_the_cpu_fallback() {
        let cpu = rank(D::Cpu, true, AdapterPreference::Auto, P::None);
        for d in [D::DiscreteGpu, D::IntegratedGpu, D::VirtualGpu, D::Other] {
            assert!(rank(d, false, AdapterPreference::Auto, P::None) < cpu);
        }
        // llvmpipe on GL reports "Other": its name makes it a CPU adapter.
        assert_eq!(rank(D::Other, true, AdapterPreference::Auto, P::None), cpu);
    }

    #[test]
    fn cpu_preference_puts_the_fallback_first() {
        let cpu = rank(D::Other, true, AdapterPreference::Cpu, P::None);
        let gpu = rank(D::DiscreteGpu, false, AdapterPreference::Cpu, P::None);
        assert!(cpu < gpu);
    }

    #[test]
    fn low_power_prefers_the_integrated_gpu() {
        let i = rank(
            D::IntegratedGpu,
            false,
            AdapterPreference::Auto,
            P::LowPower,
        );
        let d = rank(D::DiscreteGpu, false, AdapterPreference::Auto, P::LowPower);
        assert!(i < d);
        let i = rank(D::IntegratedGpu, false, AdapterPreference::Auto, P::None);
        let d = rank(D::DiscreteGpu, false, AdapterPreference::Auto, P::None);
        assert!(d < i);
    }
}
