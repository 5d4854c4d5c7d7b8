//! `stoneweather surface IN.vdb -o OUT.{usda,glb,obj,ply}`: the surface of
//! a level set or fog grid of any OpenVDB file (ours, or one edited in
//! Houdini) as a closed triangle mesh ([`crate::surface::extract()`]), with
//! every other float grid of the file sampled at its vertices as an
//! attribute and a vector grid `Cd` (or `color`) as its colours.
//!
//! The grid meshed is `--grid NAME`, or else the level set named `surface`,
//! else the first level set, else the fog volume named `density`, else the
//! first fog volume. A level set is cut at `iso` (default 0) with its inside
//! below; a fog volume at `iso` (default 0.5) with its inside above; a grid
//! of another class, named with `--grid`, is taken as a level set.

use crate::io::vdb::{read_vdb, VdbError};
use crate::io::MeshWriteError;
use crate::mesh::{MeshFormat, Provenance, UpAxis};
use crate::surface::{decimate, surface_of, SurfaceError};
use crate::volume::{sample::sample_world, Grid, GridClass, GridData};
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The mesh files `surface` writes, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFile {
    Usda,
    Glb,
    Obj,
    Ply,
}

impl MeshFile {
    /// The format of `path` by its extension, `None` for any other.
    pub fn of(path: &Path) -> Option<MeshFile> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "usda" => Some(MeshFile::Usda),
            "glb" => Some(MeshFile::Glb),
            "obj" => Some(MeshFile::Obj),
            "ply" => Some(MeshFile::Ply),
            _ => None,
        }
    }

    /// Writes `mesh` to `path` atomically (`.usda`: a stage of the mesh and
    /// its bound material, as `weathered.usda` without the volume).
    pub fn write(self, path: &Path, mesh: &crate::mesh::Mesh) -> Result<(), SurfaceJobError> {
        match self {
            MeshFile::Glb => crate::io::gltf_write::write(path, mesh)?,
            MeshFile::Obj => crate::io::obj_write::write(path, mesh)?,
            MeshFile::Ply => crate::io::ply_write::write_surface(path, mesh)?,
            MeshFile::Usda => {
                use crate::io::usda::weathered::{write_stage, SurfaceEpoch, WeatheredStage};
                let stage = WeatheredStage {
                    epochs: vec![SurfaceEpoch { time: 0.0, mesh }],
                    vdb_files: Vec::new(),
                    fields: Vec::new(),
                    up_axis: mesh.provenance.up_axis,
                    meters_per_unit: mesh.provenance.meters_per_unit,
                };
                write_stage(path, &stage).map_err(|source| SurfaceJobError::Usd {
                    path: path.to_path_buf(),
                    source,
                })?;
            }
        }
        Ok(())
    }
}

#[derive(Clone, Debug)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
    /// The grid to mesh (default: see the module doc).
    pub grid: Option<String>,
    /// The value to cut at (default 0 for a level set, 0.5 for a fog volume).
    pub iso: Option<f64>,
    /// Decimate to at most this many triangles.
    pub target_triangles: Option<usize>,
}

#[derive(Debug, thiserror::Error)]
pub enum SurfaceJobError {
    #[error(transparent)]
    OutputRefused(#[from] crate::io::paths::OutputRefused),
    #[error(transparent)]
    Vdb(#[from] VdbError),
    #[error("{}: {message}", path.display())]
    Grid { path: PathBuf, message: String },
    #[error("{}: {source}", path.display())]
    Surface {
        path: PathBuf,
        #[source]
        source: SurfaceError,
    },
    #[error("{}: unknown mesh extension (expected .usda, .glb, .obj or .ply)", .0.display())]
    Extension(PathBuf),
    #[error("--iso {}: expected a finite number", crate::num::Num(*.0))]
    Iso(f64),
    #[error("--target-triangles 0: expected at least 1 triangle")]
    Target,
    #[error(transparent)]
    MeshWrite(#[from] MeshWriteError),
    #[error("{}: {source}", path.display())]
    Usd {
        path: PathBuf,
        #[source]
        source: crate::io::usda::UsdWriteError,
    },
}

/// What `surface` made.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub(crate) output: PathBuf,
    pub(crate) grid: String,
    pub(crate) class: &'static str,
    pub(crate) iso: f64,
    pub(crate) voxel_size: f64,
    pub(crate) vertices: usize,
    pub(crate) triangles: usize,
    /// Triangles before `target_triangles` decimated, and its error (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) decimated_from: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) decimation_error: Option<f64>,
    /// The grids sampled onto the vertices.
    pub(crate) attributes: Vec<String>,
    pub(crate) colors: Option<String>,
    pub(crate) bytes: u64,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: grid {} ({} at {}), {} vertices, {} triangles, {} attributes{}",
            self.output.display(),
            self.grid,
            self.class,
            self.iso,
            self.vertices,
            self.triangles,
            self.attributes.len(),
            if self.colors.is_some() {
                " and colours"
            } else {
                ""
            }
        )
    }
}

fn class_name(c: GridClass) -> &'static str {
    match c {
        GridClass::LevelSet => "level set",
        GridClass::FogVolume => "fog volume",
        GridClass::Staggered => "staggered",
        GridClass::Unknown => "unknown class",
    }
}

/// The grid to mesh among `grids`, by the rule of the module doc.
fn choose<'a>(
    grids: &'a [Grid],
    name: Option<&str>,
    path: &Path,
) -> Result<&'a Grid, SurfaceJobError> {
    let names = || {
        grids
            .iter()
            .map(|g| format!("{} ({})", g.name, class_name(g.class)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let float = |g: &&Grid| matches!(g.data, GridData::Float(_));
    let found = match name {
        Some(n) => grids.iter().find(|g| g.name == n).ok_or_else(|| SurfaceJobError::Grid {
            path: path.to_path_buf(),
            message: format!("no grid named {n:?} (the file has {})", names()),
        })?,
        None => grids
            .iter()
            .filter(float)
            .find(|g| g.class == GridClass::LevelSet && g.name == "surface")
            .or_else(|| grids.iter().filter(float).find(|g| g.class == GridClass::LevelSet))
            .or_else(|| {
                grids
                    .iter()
                    .filter(float)
                    .find(|g| g.class == GridClass::FogVolume && g.name == "density")
            })
            .or_else(|| grids.iter().filter(float).find(|g| g.class == GridClass::FogVolume))
            .ok_or_else(|| SurfaceJobError::Grid {
                path: path.to_path_buf(),
                message: format!(
                    "no float level set or fog volume to mesh (the file has {}); name one with --grid",
                    if grids.is_empty() { "no grids".to_string() } else { names() }
                ),
            })?,
    };
    if !float(&found) {
        return Err(SurfaceJobError::Grid {
            path: path.to_path_buf(),
            message: format!(
                "grid {:?} is a vector grid; a surface needs a float grid",
                found.name
            ),
        });
    }
    Ok(found)
}

/// Reads `job.input`, meshes the chosen grid, samples the others and writes
/// `job.output` atomically.
pub fn run(job: &Job) -> Result<Summary, SurfaceJobError> {
    let format =
        MeshFile::of(&job.output).ok_or_else(|| SurfaceJobError::Extension(job.output.clone()))?;
    if let Some(v) = job.iso {
        if !v.is_finite() {
            return Err(SurfaceJobError::Iso(v));
        }
    }
    if job.target_triangles == Some(0) {
        return Err(SurfaceJobError::Target);
    }
    crate::io::paths::check_output(&job.input, &job.output)?;
    let grids: Vec<Grid> = read_vdb(&job.input)?.into_iter().map(|g| g.grid).collect();
    let grid = choose(&grids, job.grid.as_deref(), &job.input)?;
    let fog = grid.class == GridClass::FogVolume;
    let iso = job.iso.unwrap_or(if fog { 0.5 } else { 0.0 });
    let provenance = Provenance {
        source: job.input.clone(),
        format: MeshFormat::Vdb,
        up_axis: UpAxis::Y,
        meters_per_unit: 1.0,
    };
    let mut mesh = surface_of(grid, iso as f32, !fog, &provenance).map_err(|source| {
        SurfaceJobError::Surface {
            path: job.input.clone(),
            source,
        }
    })?;
    let mut attributes = Vec::new();
    let mut colors = None;
    for g in &grids {
        if std::ptr::eq(g, grid) || g.class == GridClass::LevelSet {
            continue;
        }
        match &g.data {
            GridData::Float(tree) => {
                let values: Vec<f32> = mesh
                    .positions
                    .par_iter()
                    .map(|p| sample_world(tree, &g.transform, p.to_array()))
                    .collect();
                mesh.attributes.insert(g.name.clone(), values);
                attributes.push(g.name.clone());
            }
            GridData::Vec3(tree) if colors.is_none() && (g.name == "Cd" || g.name == "color") => {
                mesh.colors = Some(
                    mesh.positions
                        .par_iter()
                        .map(|p| Vec3::from(sample_world(tree, &g.transform, p.to_array())))
                        .collect(),
                );
                colors = Some(g.name.clone());
            }
            GridData::Vec3(_) => {}
        }
    }
    let mut decimated_from = None;
    let mut decimation_error = None;
    if let Some(n) = job.target_triangles {
        let (m, d) = decimate(&mesh, n);
        if d.after < d.before {
            decimated_from = Some(d.before);
            decimation_error = Some(d.error);
        }
        mesh = m;
    }
    format.write(&job.output, &mesh)?;
    Ok(Summary {
        output: job.output.clone(),
        grid: grid.name.clone(),
        class: class_name(grid.class),
        iso,
        voxel_size: grid.transform.voxel_size,
        vertices: mesh.positions.len(),
        triangles: mesh.triangles.len(),
        decimated_from,
        decimation_error,
        attributes,
        colors,
        bytes: std::fs::metadata(&job.output).map_or(0, |m| m.len()),
    })
}
