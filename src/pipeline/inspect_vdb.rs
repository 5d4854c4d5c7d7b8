//! `stoneweather inspect file.vdb`: one entry per grid of an OpenVDB file.

use crate::io::vdb::{compression_to_string, ReadGrid};
use serde::Serialize;
use std::fmt;

/// The figures of one grid. Field names are the JSON keys of `inspect --json`.
#[derive(Clone, Debug, Serialize)]
pub struct GridReport {
    pub(crate) name: String,
    /// OpenVDB value type: `float` or `vec3s`.
    #[serde(rename = "type")]
    pub(crate) value_type: &'static str,
    /// `level set`, `fog volume`, `staggered` or `unknown`.
    pub(crate) class: &'static str,
    /// World units per voxel.
    pub(crate) voxel_size: f64,
    /// Active voxels, active tiles counted by the voxels they cover.
    pub(crate) active_voxels: u64,
    /// Inclusive index-space bounds of the active voxels (null when empty).
    pub(crate) bbox_min: Option<[i32; 3]>,
    pub(crate) bbox_max: Option<[i32; 3]>,
    /// Minimum and maximum active value: a number for float grids, a list of
    /// three per-component figures for vec3s grids; null when empty.
    pub(crate) min: serde_json::Value,
    pub(crate) max: serde_json::Value,
    /// Stored as 16-bit halves.
    pub(crate) half: bool,
    /// As OpenVDB names it: `none`, `zip`, `blosc`, `active values`,
    /// `zip + active values` or `blosc + active values`.
    pub(crate) compression: String,
}

/// The report of a whole file.
#[derive(Clone, Debug, Serialize)]
pub struct VdbReport {
    pub(crate) grids: Vec<GridReport>,
}

impl VdbReport {
    pub fn new(grids: &[ReadGrid]) -> Self {
        let grids = grids
            .iter()
            .map(|rg| {
                let g = &rg.grid;
                let s = g.stats();
                let num = |v: &[f32]| match v.len() {
                    0 => serde_json::Value::Null,
                    1 => serde_json::json!(v[0] as f64),
                    _ => serde_json::json!(v.iter().map(|x| *x as f64).collect::<Vec<_>>()),
                };
                GridReport {
                    name: g.name.clone(),
                    value_type: g.value_type(),
                    class: g.class.as_str(),
                    voxel_size: g.transform.voxel_size,
                    active_voxels: s.active_voxels,
                    bbox_min: s.bbox.map(|b| b.0),
                    bbox_max: s.bbox.map(|b| b.1),
                    min: num(&s.min),
                    max: num(&s.max),
                    half: rg.half,
                    compression: compression_to_string(rg.compression),
                }
            })
            .collect();
        VdbReport { grids }
    }
}

impl fmt::Display for VdbReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "grids: {}", self.grids.len())?;
        for g in &self.grids {
            writeln!(f, "grid {:?}", g.name)?;
            writeln!(f, "  type:          {}", g.value_type)?;
            writeln!(f, "  class:         {}", g.class)?;
            writeln!(f, "  voxel size:    {}", g.voxel_size)?;
            writeln!(f, "  active voxels: {}", g.active_voxels)?;
            match (g.bbox_min, g.bbox_max) {
                (Some(a), Some(b)) => writeln!(f, "  bbox (index):  {a:?} .. {b:?}")?,
                _ => writeln!(f, "  bbox (index):  empty")?,
            }
            writeln!(f, "  min, max:      {}, {}", g.min, g.max)?;
            writeln!(
                f,
                "  precision:     {}",
                if g.half { "half" } else { "full" }
            )?;
            writeln!(f, "  compression:   {}", g.compression)?;
        }
        Ok(())
    }
}
