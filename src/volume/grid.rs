//! A named grid: a tree of `f32` or `Vec3` values, its class, transform and
//! extra metadata.

use super::transform::Transform;
use super::tree::{cell_origin, Lower, RootEntry, Tree, Upper};

/// What a grid means, as OpenVDB's `class` metadata says it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GridClass {
    /// A narrow-band signed distance field (negative inside).
    LevelSet,
    /// A density field, 0 outside.
    FogVolume,
    /// A staggered (MAC) vector grid.
    Staggered,
    /// Anything else.
    Unknown,
}

impl GridClass {
    /// The metadata string: `level set`, `fog volume`, `staggered`, `unknown`.
    pub fn as_str(&self) -> &'static str {
        match self {
            GridClass::LevelSet => "level set",
            GridClass::FogVolume => "fog volume",
            GridClass::Staggered => "staggered",
            GridClass::Unknown => "unknown",
        }
    }

    /// Parses the metadata string; unknown strings give [`GridClass::Unknown`].
    pub fn parse(s: &str) -> Self {
        match s {
            "level set" => GridClass::LevelSet,
            "fog volume" => GridClass::FogVolume,
            "staggered" => GridClass::Staggered,
            _ => GridClass::Unknown,
        }
    }
}

/// The tree of a grid, by value type.
#[derive(Clone, Debug)]
pub enum GridData {
    /// Scalar values (density, distance, moisture ...).
    Float(Tree<f32>),
    /// Three-component values (a `Cd` colour, a vector field).
    Vec3(Tree<[f32; 3]>),
}

/// A metadata entry carried through unchanged (for example `creator` or
/// `vector_type`): its name, OpenVDB type name and payload bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtraMetadata {
    pub(crate) name: String,
    pub(crate) type_name: String,
    pub(crate) bytes: Vec<u8>,
}

/// A grid: name, class, transform and tree.
#[derive(Clone, Debug)]
pub struct Grid {
    pub name: String,
    pub class: GridClass,
    pub transform: Transform,
    pub data: GridData,
    /// Metadata besides what writers derive (name, class, statistics).
    pub extra_metadata: Vec<ExtraMetadata>,
}

impl Grid {
    /// A float grid with an empty tree.
    pub fn new_float(name: &str, class: GridClass, transform: Transform, background: f32) -> Self {
        Grid {
            name: name.to_string(),
            class,
            transform,
            data: GridData::Float(Tree::new(background)),
            extra_metadata: Vec::new(),
        }
    }

    /// A Vec3 grid with an empty tree.
    pub fn new_vec3(
        name: &str,
        class: GridClass,
        transform: Transform,
        background: [f32; 3],
    ) -> Self {
        Grid {
            name: name.to_string(),
            class,
            transform,
            data: GridData::Vec3(Tree::new(background)),
            extra_metadata: Vec::new(),
        }
    }

    /// OpenVDB's value type name: `float` or `vec3s`.
    pub fn value_type(&self) -> &'static str {
        match self.data {
            GridData::Float(_) => "float",
            GridData::Vec3(_) => "vec3s",
        }
    }

    /// The float tree, if this is a float grid.
    pub fn float_tree(&self) -> Option<&Tree<f32>> {
        match &self.data {
            GridData::Float(t) => Some(t),
            GridData::Vec3(_) => None,
        }
    }

    /// The Vec3 tree, if this is a Vec3 grid.
    pub fn vec3_tree(&self) -> Option<&Tree<[f32; 3]>> {
        match &self.data {
            GridData::Vec3(t) => Some(t),
            GridData::Float(_) => None,
        }
    }

    /// Statistics of the active values.
    pub fn stats(&self) -> super::Stats {
        match &self.data {
            GridData::Float(t) => super::Stats::of(t),
            GridData::Vec3(t) => super::Stats::of(t),
        }
    }

    /// A narrow-band level set of a sphere: `center` and `radius` in world
    /// units, band of `half_width` voxels each side, background
    /// `half_width × voxel_size` (OpenVDB's `createLevelSetSphere` convention).
    pub fn level_set_sphere(
        name: &str,
        radius: f64,
        center: [f64; 3],
        voxel_size: f64,
        half_width: f64,
    ) -> Self {
        let transform = Transform::new(voxel_size, [0.0; 3]);
        let bg = (half_width * voxel_size) as f32;
        let mut tree = Tree::new(bg);
        let c = transform.world_to_index(center);
        let r = radius / voxel_size;
        let reach = (r + half_width).ceil() as i32 + 1;
        let lo = [
            c[0] as i32 - reach,
            c[1] as i32 - reach,
            c[2] as i32 - reach,
        ];
        for i in lo[0]..=lo[0] + 2 * reach {
            for j in lo[1]..=lo[1] + 2 * reach {
                for k in lo[2]..=lo[2] + 2 * reach {
                    let d = ((i as f64 - c[0]).powi(2)
                        + (j as f64 - c[1]).powi(2)
                        + (k as f64 - c[2]).powi(2))
                    .sqrt()
                        - r;
                    if d.abs() < half_width {
                        tree.set([i, j, k], (d * voxel_size) as f32);
                    }
                }
            }
        }
        // Signed flood fill: inactive values inside the sphere become -background,
        // in leaves and as tiles, without adding nodes.
        let inside = |p: [f64; 3]| {
            ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt() < r
        };
        let centre = |o: [i32; 3], side: i32| {
            let h = (side as f64 - 1.0) / 2.0;
            [o[0] as f64 + h, o[1] as f64 + h, o[2] as f64 + h]
        };
        for e in tree.root.values_mut() {
            let RootEntry::Child(u) = e else { continue };
            for n in 0..Upper::<f32>::NUM {
                if !u.is_child(n) && !u.is_value_on(n) {
                    let o = cell_origin(u.origin, n, 5, 7);
                    if inside(centre(o, 128)) {
                        u.set_tile(n, -bg, false);
                    }
                }
            }
            for l in u.iter_children_mut() {
                for n in 0..Lower::<f32>::NUM {
                    if !l.is_child(n) && !l.is_value_on(n) {
                        let o = cell_origin(l.origin, n, 4, 3);
                        if inside(centre(o, 8)) {
                            l.set_tile(n, -bg, false);
                        }
                    }
                }
                for leaf in l.iter_children_mut() {
                    for n in 0..512 {
                        if !leaf.is_on(n) {
                            let o = cell_origin(leaf.origin, n, 3, 0);
                            if inside(centre(o, 1)) {
                                leaf.values[n] = -bg;
                            }
                        }
                    }
                }
            }
        }
        Grid {
            name: name.to_string(),
            class: GridClass::LevelSet,
            transform,
            data: GridData::Float(tree),
            extra_metadata: Vec::new(),
        }
    }
}
