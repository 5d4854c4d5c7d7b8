//! `stoneweather inspect`: what a mesh file holds, as a person or a script
//! reads it.

use crate::mesh::Mesh;
use serde::Serialize;
use std::fmt;

/// The figures of one mesh. Field names are the JSON keys of
/// `inspect --json` (schemas/inspect-mesh.schema.json).
#[derive(Clone, Debug, Serialize)]
pub struct MeshReport {
    pub(crate) format: &'static str,
    pub(crate) vertices: usize,
    pub(crate) unreferenced_vertices: usize,
    pub(crate) triangles: usize,
    pub(crate) polygons: usize,
    pub(crate) bbox_min: [f64; 3],
    pub(crate) bbox_max: [f64; 3],
    pub(crate) boundary_edges: usize,
    pub(crate) non_manifold_edges: usize,
    pub(crate) components: usize,
    pub(crate) degenerate_triangles: usize,
    pub(crate) watertight: bool,
    pub(crate) meters_per_unit: f64,
    pub(crate) up_axis: &'static str,
    /// Optional per-vertex data present: "normals", "colors" and attribute names.
    pub(crate) vertex_data: Vec<String>,
    /// USD only: the Mesh prims read, in stage order.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) prims: Option<Vec<crate::io::usd::PrimSummary>>,
}

impl MeshReport {
    /// Reads `path` and reports on it (with the prim list for USD files).
    pub fn of_file(path: &std::path::Path) -> Result<Self, crate::io::ReadError> {
        match crate::io::mesh_format_of(path)? {
            crate::mesh::MeshFormat::Usda
            | crate::mesh::MeshFormat::Usdc
            | crate::mesh::MeshFormat::Usdz => {
                let (mesh, prims) = crate::io::usd::read_with_prims(path)?;
                let mesh = crate::io::check(mesh, path)?;
                Ok(MeshReport {
                    prims: Some(prims),
                    ..MeshReport::new(&mesh)
                })
            }
            _ => Ok(MeshReport::new(&crate::io::read_mesh(path)?)),
        }
    }

    pub fn new(mesh: &Mesh) -> Self {
        let t = mesh.topology();
        let (lo, hi) = mesh.bounds().unwrap_or_default();
        let mut vertex_data = Vec::new();
        if mesh.normals.is_some() {
            vertex_data.push("normals".to_string());
        }
        if mesh.colors.is_some() {
            vertex_data.push("colors".to_string());
        }
        vertex_data.extend(mesh.attributes.keys().cloned());
        MeshReport {
            format: mesh.provenance.format.as_str(),
            vertices: mesh.positions.len(),
            unreferenced_vertices: t.unreferenced_vertices,
            triangles: mesh.triangles.len(),
            polygons: mesh.source_polygons,
            bbox_min: lo.to_array(),
            bbox_max: hi.to_array(),
            boundary_edges: t.boundary_edges,
            non_manifold_edges: t.non_manifold_edges,
            components: t.components,
            degenerate_triangles: t.degenerate_triangles,
            watertight: t.watertight,
            meters_per_unit: mesh.provenance.meters_per_unit,
            up_axis: mesh.provenance.up_axis.as_str(),
            vertex_data,
            prims: None,
        }
    }
}

impl fmt::Display for MeshReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = |a: [f64; 3]| format!("({:.6}, {:.6}, {:.6})", a[0], a[1], a[2]);
        writeln!(f, "format:                {}", self.format)?;
        writeln!(
            f,
            "vertices:              {} ({} unreferenced)",
            self.vertices, self.unreferenced_vertices
        )?;
        writeln!(
            f,
            "triangles:             {} (from {} polygons)",
            self.triangles, self.polygons
        )?;
        writeln!(
            f,
            "bounding box (m):      {} .. {}",
            v(self.bbox_min),
            v(self.bbox_max)
        )?;
        writeln!(f, "boundary edges:        {}", self.boundary_edges)?;
        writeln!(f, "non-manifold edges:    {}", self.non_manifold_edges)?;
        writeln!(f, "components:            {}", self.components)?;
        writeln!(f, "degenerate triangles:  {}", self.degenerate_triangles)?;
        writeln!(
            f,
            "watertight:            {}",
            if self.watertight { "yes" } else { "no" }
        )?;
        writeln!(f, "meters per unit:       {}", self.meters_per_unit)?;
        writeln!(f, "up axis:               {}", self.up_axis)?;
        let data = if self.vertex_data.is_empty() {
            "none".to_string()
        } else {
            self.vertex_data.join(", ")
        };
        write!(f, "vertex data:           {data}")?;
        for p in self.prims.iter().flatten() {
            write!(
                f,
                "\nprim {}: {} points, {} faces ({} holes), {} triangles, subdivision {}",
                p.path, p.points, p.faces, p.holes, p.triangles, p.subdivision_scheme
            )?;
        }
        Ok(())
    }
}
