//! One mesh from many parts: the primitives of a glTF scene or the Mesh
//! prims of a USD stage, each already in world space.
//!
//! Parts are concatenated in order, their triangle indices offset by the
//! vertices before them. A per-vertex array that only some parts carry is
//! kept, and filled for the parts that lack it: zero normals, white colours,
//! zero attributes.

use super::{Mesh, Provenance};
use glam::{DVec3, Vec3};
use std::collections::{BTreeMap, BTreeSet};

/// One part: vertices, triangles by the part's own vertex indices, and its
/// optional per-vertex arrays (each of `positions.len()` values).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshPart {
    pub(crate) positions: Vec<DVec3>,
    pub(crate) triangles: Vec<[u32; 3]>,
    pub(crate) normals: Option<Vec<Vec3>>,
    pub(crate) colors: Option<Vec<Vec3>>,
    pub(crate) attributes: BTreeMap<String, Vec<f32>>,
}

/// The parts so far, concatenated.
#[derive(Clone, Debug, Default)]
pub struct Assembly {
    all: MeshPart,
}

impl Assembly {
    /// Vertices so far.
    pub fn vertices(&self) -> usize {
        self.all.positions.len()
    }

    /// Triangles so far.
    pub fn triangles(&self) -> usize {
        self.all.triangles.len()
    }

    /// Appends `part` after the parts before it.
    pub fn push(&mut self, part: MeshPart) {
        let MeshPart {
            positions,
            triangles,
            normals,
            colors,
            mut attributes,
        } = part;
        let all = &mut self.all;
        let base = all.positions.len();
        let n = positions.len();
        all.triangles
            .extend(triangles.iter().map(|t| t.map(|i| i + base as u32)));
        all.positions.extend(positions);
        append(&mut all.normals, base, n, Vec3::ZERO, normals);
        append(&mut all.colors, base, n, Vec3::ONE, colors);
        let names: BTreeSet<String> = all
            .attributes
            .keys()
            .chain(attributes.keys())
            .cloned()
            .collect();
        for name in names {
            let mut slot = all.attributes.remove(&name);
            append(&mut slot, base, n, 0.0, attributes.remove(&name));
            if let Some(s) = slot {
                all.attributes.insert(name, s);
            }
        }
    }

    /// The mesh of all the parts.
    pub fn into_mesh(self, source_polygons: usize, provenance: Provenance) -> Mesh {
        let MeshPart {
            positions,
            triangles,
            normals,
            colors,
            attributes,
        } = self.all;
        Mesh {
            positions,
            triangles,
            normals,
            colors,
            attributes,
            source_polygons,
            provenance,
        }
    }
}

/// Appends the `n` values of one part to a per-vertex array that holds
/// `base` values so far, creating it (filled with `fill`) when the first
/// part that has it comes, and filling where a part lacks it.
fn append<T: Copy>(
    slot: &mut Option<Vec<T>>,
    base: usize,
    n: usize,
    fill: T,
    values: Option<Vec<T>>,
) {
    match (slot.as_mut(), values) {
        (Some(s), Some(v)) => s.extend(v),
        (Some(s), None) => s.extend(std::iter::repeat_n(fill, n)),
        (None, Some(v)) => {
            let mut s = vec![fill; base];
            s.extend(v);
            *slot = Some(s);
        }
        (None, None) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(offset: f64, normals: bool, attr: Option<&str>) -> MeshPart {
        let positions = vec![
            DVec3::new(offset, 0.0, 0.0),
            DVec3::new(offset + 1.0, 0.0, 0.0),
            DVec3::new(offset, 1.0, 0.0),
        ];
        MeshPart {
            positions,
            triangles: vec![[0, 1, 2]],
            normals: normals.then(|| vec![Vec3::Z; 3]),
            colors: None,
            attributes: attr
                .map(|a| (a.to_string(), vec![0.5; 3]))
                .into_iter()
                .collect(),
        }
    }

    #[test]
    fn arrays_some_parts_lack_are_filled_for_them() {
        let mut a = Assembly::default();
        a.push(part(0.0, false, Some("wet")));
        a.push(part(2.0, true, None));
        a.push(part(4.0, false, Some("salt")));
        assert_eq!((a.vertices(), a.triangles()), (9, 3));
        let provenance = Provenance {
            source: "parts".into(),
            format: crate::mesh::MeshFormat::Obj,
            up_axis: crate::mesh::UpAxis::Y,
            meters_per_unit: 1.0,
        };
        let m = a.into_mesh(3, provenance);
        assert_eq!(m.triangles, vec![[0, 1, 2], [3, 4, 5], [6, 7, 8]]);
        let normals = m.normals.clone().expect("the second part has normals");
        assert_eq!(normals[..3], [Vec3::ZERO; 3]);
        assert_eq!(normals[3..6], [Vec3::Z; 3]);
        assert_eq!(normals[6..], [Vec3::ZERO; 3]);
        assert!(m.colors.is_none());
        assert_eq!(m.attributes["wet"], [0.5, 0.5, 0.5, 0., 0., 0., 0., 0., 0.]);
        assert_eq!(
            m.attributes["salt"],
            [0., 0., 0., 0., 0., 0., 0.5, 0.5, 0.5]
        );
        assert!(m.validate().is_ok());
    }
}
