//! `stoneweather exposure`: a mesh in, the mesh out with per-vertex `wetness`,
//! `deposit` and `salt` in [0, 1] and vertex colors (red deposit, green salt, blue
//! wetness), as PLY (float vertex properties) or USD (float primvars).

use crate::exposure::{compute, ExposureError, Maps, Options, MAP_NAMES};
use crate::io::{read_mesh, ReadError};
use crate::mesh::Mesh;
use glam::DVec3;
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
    /// The direction the rain falls, in the mesh's frame; default: down its up axis.
    pub rain_dir: Option<DVec3>,
    /// Rays per vertex and source.
    pub rays: usize,
    /// Take the maps the input mesh carries (vertex attributes or primvars named
    /// wetness, deposit, salt) instead of computing them.
    pub use_mesh_maps: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum ExposureJobError {
    #[error(transparent)]
    OutputRefused(#[from] crate::io::paths::OutputRefused),
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("{}: {error}", path.display())]
    Exposure { path: PathBuf, error: ExposureError },
    #[error("{}: vertex attribute {name:?}: vertex {vertex} has {}, expected a value in [0, 1]", path.display(), crate::num::Num(f64::from(*value)))]
    BadMap {
        path: PathBuf,
        name: String,
        vertex: usize,
        value: f32,
    },
    #[error("{}: unknown output extension (expected .ply or .usda)", path.display())]
    Format { path: PathBuf },
    #[error("{}: cannot write: {error}", path.display())]
    Write { path: PathBuf, error: String },
}

/// What was written.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub(crate) output: PathBuf,
    pub(crate) vertices: usize,
    /// Map name and where it came from: "computed" or "mesh".
    pub(crate) maps: Vec<(String, &'static str)>,
    pub(crate) mean_wetness: f64,
    pub(crate) mean_deposit: f64,
    pub(crate) mean_salt: f64,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} vertices, mean wetness {:.3}, deposit {:.3}, salt {:.3}",
            self.output.display(),
            self.vertices,
            self.mean_wetness,
            self.mean_deposit,
            self.mean_salt
        )?;
        for (name, from) in &self.maps {
            if *from == "mesh" {
                write!(f, " ({name} from the input mesh)")?;
            }
        }
        Ok(())
    }
}

/// The output kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    Ply,
    Usda,
}

pub fn output_format(path: &Path) -> Result<OutputFormat, ExposureJobError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("ply") => Ok(OutputFormat::Ply),
        Some("usda") => Ok(OutputFormat::Usda),
        _ => Err(ExposureJobError::Format {
            path: path.to_path_buf(),
        }),
    }
}

pub fn run(job: &Job) -> Result<Summary, ExposureJobError> {
    let format = output_format(&job.output)?;
    crate::io::paths::check_output(&job.input, &job.output)?;
    let mesh = read_mesh(&job.input)?;
    let (maps, sources) = maps_for(&mesh, job.rain_dir, job.rays, job.use_mesh_maps, &job.input)?;
    write_maps(&mesh, &maps, &job.output, format)?;
    let mean = |v: &[f32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len().max(1) as f64;
    Ok(Summary {
        output: job.output.clone(),
        vertices: mesh.positions.len(),
        maps: MAP_NAMES
            .iter()
            .map(|n| n.to_string())
            .zip(sources)
            .collect(),
        mean_wetness: mean(&maps.wetness),
        mean_deposit: mean(&maps.deposit),
        mean_salt: mean(&maps.salt),
    })
}

/// The vertex attribute `name` (lower case) of `mesh`, or the same name in
/// upper case, as glTF's application-specific attributes are written
/// (`_WETNESS`, read as `WETNESS`).
pub fn attribute<'a>(mesh: &'a Mesh, name: &str) -> Option<&'a Vec<f32>> {
    mesh.attributes
        .get(name)
        .or_else(|| mesh.attributes.get(&name.to_ascii_uppercase()))
}

/// Computes the maps, then replaces each the mesh carries when asked to.
pub fn maps_for(
    mesh: &Mesh,
    rain_dir: Option<DVec3>,
    rays: usize,
    use_mesh_maps: bool,
    path: &Path,
) -> Result<(Maps, [&'static str; 3]), ExposureJobError> {
    let bad = |error| ExposureJobError::Exposure {
        path: path.to_path_buf(),
        error,
    };
    let mut options = Options::for_mesh(mesh);
    if let Some(d) = rain_dir {
        options = options.with_rain_dir(d).map_err(bad)?;
    }
    options.rays = rays;
    let mut maps = compute(mesh, &options).map_err(bad)?;
    let mut sources = ["computed"; 3];
    if use_mesh_maps {
        for (k, name) in MAP_NAMES.iter().enumerate() {
            let Some(values) = attribute(mesh, name) else {
                continue;
            };
            if let Some((vertex, &value)) = values
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && (0.0..=1.0).contains(*v)))
            {
                return Err(ExposureJobError::BadMap {
                    path: path.to_path_buf(),
                    name: name.to_string(),
                    vertex,
                    value,
                });
            }
            let target = match k {
                0 => &mut maps.wetness,
                1 => &mut maps.deposit,
                _ => &mut maps.salt,
            };
            *target = values.clone();
            sources[k] = "mesh";
        }
    }
    Ok((maps, sources))
}

/// Writes the mesh with its maps as PLY or USD.
pub fn write_maps(
    mesh: &Mesh,
    maps: &Maps,
    output: &Path,
    format: OutputFormat,
) -> Result<(), ExposureJobError> {
    let colors: Vec<[f32; 3]> = (0..mesh.positions.len()).map(|i| maps.color(i)).collect();
    let named = maps.named();
    let props: Vec<(&str, &[f32])> = named.iter().map(|(n, v)| (*n, v.as_slice())).collect();
    let result = match format {
        OutputFormat::Ply => {
            let bytes: Vec<[u8; 3]> = colors
                .iter()
                .map(|c| c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8))
                .collect();
            crate::io::ply_write::write(output, mesh, &props, Some(&bytes))
                .map_err(|e| e.to_string())
        }
        OutputFormat::Usda => crate::io::usda::mesh::write_mesh(output, mesh, &props, &colors)
            .map_err(|e| e.to_string()),
    };
    result.map_err(|error| ExposureJobError::Write {
        path: output.to_path_buf(),
        error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_attribute_is_found_by_its_name_or_in_upper_case_as_gltf_writes_it() {
        let mut m = Mesh::from_triangles(vec![glam::DVec3::ZERO; 3], vec![[0, 1, 2]]);
        m.attributes.insert("WETNESS".into(), vec![0.5]);
        m.attributes.insert("mask_soot".into(), vec![2.0]);
        assert_eq!(attribute(&m, "wetness"), Some(&vec![0.5]));
        assert_eq!(attribute(&m, "mask_soot"), Some(&vec![2.0]));
        assert_eq!(attribute(&m, "salt"), None);
    }
}
