//! What a job's grids will take in memory, checked before the work starts.
//!
//! A farm slot has a memory limit, and a job that outgrows it is killed
//! hours in, or drags the machine into swap. So a weathering job's peak is
//! estimated from its voxel count before the cage is built (from the slabs
//! asked for) and again once the cage is known, and a job over the limit is
//! refused with both figures. The limit is `--max-memory`, or the machine's
//! physical memory (`MemTotal` of `/proc/meminfo`) where none is given.

/// Peak resident bytes of a weathering run per slab voxel: the simulation's
/// state, lattice links and species, the density field and the world grids
/// resampled at the end. The sphinx-sized century (10.13 million voxels,
/// 32³ slabs, every output) peaks at 10,177,276 KiB (docs/benchmarks.md,
/// "The sphinx-sized century against the tree the weather issue was filed
/// on"), 1,029 bytes a voxel; rounded up.
pub const WEATHER_BYTES_PER_VOXEL: u64 = 1100;

/// What the implicit sub-steps add per slab voxel: their two systems
/// (the moist voxels' pressures, the wet voxels' loads of every mobile
/// species, each with its links and five solver vectors) hold some 550
/// bytes per wet voxel at their peak (docs/benchmarks.md, "`--stepping
/// implicit` from the command line"); counted for every voxel, since a
/// porous stone can soak its whole cage, and rounded up.
pub const IMPLICIT_BYTES_PER_VOXEL: u64 = 600;

/// Peak resident bytes per slab voxel under `stepping`.
pub fn weather_bytes_per_voxel(stepping: crate::sim::Stepping) -> u64 {
    match stepping {
        crate::sim::Stepping::Explicit => WEATHER_BYTES_PER_VOXEL,
        crate::sim::Stepping::Implicit => WEATHER_BYTES_PER_VOXEL + IMPLICIT_BYTES_PER_VOXEL,
    }
}

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// The machine's physical memory in bytes, where `/proc/meminfo` says.
pub fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The bytes a job may use: `max_gib` GiB where given, else the machine's
/// physical memory (no limit where that is unknown).
pub fn limit(max_gib: Option<f64>) -> u64 {
    match max_gib {
        Some(g) => (g * GIB) as u64,
        None => physical_memory().unwrap_or(u64::MAX),
    }
}

/// The most slab voxels a weathering job under `stepping` may hold within
/// `limit` bytes.
pub fn weather_voxels(limit: u64, stepping: crate::sim::Stepping) -> u64 {
    limit / weather_bytes_per_voxel(stepping)
}

/// Bytes as GiB for messages, to one decimal.
pub fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / GIB)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_machine_reports_its_memory_and_a_given_limit_wins() {
        // Linux always has /proc/meminfo; a machine under 64 MiB runs nothing.
        let m = physical_memory().expect("MemTotal");
        assert!(m > 64 << 20, "{m}");
        assert_eq!(limit(None), m);
        assert_eq!(limit(Some(2.0)), 2 << 30);
        use crate::sim::Stepping;
        assert_eq!(
            weather_voxels(8 << 30, Stepping::Explicit),
            (8u64 << 30) / WEATHER_BYTES_PER_VOXEL
        );
        assert!(
            weather_voxels(8 << 30, Stepping::Implicit)
                < weather_voxels(8 << 30, Stepping::Explicit)
        );
        assert_eq!(gib(3 << 29), "1.5 GiB");
    }
}
