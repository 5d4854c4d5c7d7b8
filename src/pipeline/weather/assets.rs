//! The weathered asset's files: the world grids, the surfaces and the
//! stage that ties them together, per epoch.

use super::WeatherJobError;
use crate::io::vdb::{write_vdb, WriteOptions};
use crate::mesh::Mesh;
use crate::pipeline::outputs::{Output, Weathered};
use crate::volume::Grid;
use std::path::{Path, PathBuf};

/// An earlier state of a job with epochs: its time, surface and `.vdb`.
pub struct Epoch {
    pub(crate) years: f64,
    pub(crate) surface: Mesh,
    /// The file name of its grids beside the stage, where written.
    pub(crate) vdb: Option<String>,
}

/// `weathered.NNNN.vdb`, the grids of epoch `k`.
pub fn epoch_vdb(k: u32) -> String {
    format!("weathered.{k:04}.vdb")
}

/// Writes the world grids of `assets` to `path` atomically.
pub(super) fn write_world(
    path: &Path,
    half: bool,
    assets: &Weathered,
) -> Result<PathBuf, WeatherJobError> {
    let grids: Vec<Grid> = assets.world.grids().into_iter().cloned().collect();
    let options = WriteOptions {
        half,
        ..WriteOptions::default()
    };
    write_vdb(path, &grids, &options)?;
    Ok(path.to_path_buf())
}

/// Writes the `outputs` of `assets` into `dir`, each atomically; returns
/// their paths. `history` are the earlier states of a job with epochs, and
/// `last` the time of `assets` and the `.vdb` the stage names for it.
pub fn write_assets(
    dir: &Path,
    outputs: &[Output],
    half: bool,
    assets: &Weathered,
    history: &[Epoch],
    last: (f64, &str),
) -> Result<Vec<PathBuf>, WeatherJobError> {
    let mut written = Vec::new();
    let mut list = outputs.to_vec();
    list.sort();
    list.dedup();
    for o in list {
        let path = dir.join(o.file_name());
        match o {
            Output::Vdb => {
                write_world(&path, half, assets)?;
            }
            Output::Ply => crate::io::ply_write::write_surface(&path, &assets.surface)?,
            Output::Glb => crate::io::gltf_write::write(&path, &assets.surface)?,
            Output::Obj => crate::io::obj_write::write(&path, &assets.surface)?,
            Output::Usd => {
                let stage = weathered_stage(assets, outputs.contains(&Output::Vdb), history, last);
                crate::io::usda::weathered::write_stage(&path, &stage).map_err(|source| {
                    WeatherJobError::Usd {
                        path: path.clone(),
                        source,
                    }
                })?;
            }
        }
        written.push(path);
    }
    Ok(written)
}

/// The USD stage of `assets`: the surface, and with `with_volume` a Volume
/// whose fields are every grid of `weathered.vdb` (`density` and `Cd` also
/// as `field:color`, the name Cycles' Hydra delegate binds). With a
/// `history` of earlier epochs, the surfaces and `.vdb` paths are time
/// samples in years, `last` giving the time and `.vdb` of `assets`.
pub fn weathered_stage<'a>(
    assets: &'a Weathered,
    with_volume: bool,
    history: &'a [Epoch],
    last: (f64, &str),
) -> crate::io::usda::weathered::WeatheredStage<'a> {
    use crate::io::usda::weathered::{SurfaceEpoch, VolumeField, WeatheredStage};
    use crate::volume::{GridClass, GridData};
    let mut fields = Vec::new();
    if with_volume {
        for g in assets.world.grids() {
            let data_type = match g.data {
                GridData::Float(_) => "float",
                GridData::Vec3(_) => "float3",
            };
            let class = match g.class {
                GridClass::LevelSet => Some("levelSet".to_string()),
                GridClass::FogVolume => Some("fogVolume".to_string()),
                _ => None,
            };
            fields.push(VolumeField {
                name: g.name.clone(),
                grid: g.name.clone(),
                data_type: data_type.into(),
                class: class.clone(),
            });
            if g.name == "Cd" {
                fields.push(VolumeField {
                    name: "color".into(),
                    grid: g.name.clone(),
                    data_type: data_type.into(),
                    class,
                });
            }
        }
    }
    let mut epochs: Vec<SurfaceEpoch> = history
        .iter()
        .map(|e| SurfaceEpoch {
            time: e.years,
            mesh: &e.surface,
        })
        .collect();
    epochs.push(SurfaceEpoch {
        time: if history.is_empty() { 0.0 } else { last.0 },
        mesh: &assets.surface,
    });
    let vdb_files = if !with_volume {
        Vec::new()
    } else if history.is_empty() {
        vec![(0.0, last.1.to_string())]
    } else {
        history
            .iter()
            .filter_map(|e| e.vdb.clone().map(|v| (e.years, v)))
            .chain(std::iter::once((last.0, last.1.to_string())))
            .collect()
    };
    WeatheredStage {
        epochs,
        vdb_files,
        fields,
        up_axis: assets.surface.provenance.up_axis,
        meters_per_unit: assets.surface.provenance.meters_per_unit,
    }
}
