//! World-space grids of a weathered stone, built on the exact signed distance
//! of the input mesh.
//!
//! The stone is described by a [`StoneFields`] source: at any world point it
//! gives the scalar fields (mineral volume fractions, moisture, decay, crust
//! thickness, ...), the linear albedo and, where erosion has removed stone, a
//! cut `c(p)` whose negative side is the stone that remains. The weathered
//! surface is the zero set of
//!
//! `φ_w(p) = max(φ₀(p), c(p))`
//!
//! with φ₀ the input's exact signed distance (negative inside, world units):
//! the intersection of the input solid with what erosion left. Where nothing
//! eroded `c` is absent and `φ_w = φ₀`, so the surface keeps the input's detail
//! at any voxel size; where stone was removed the cut moves it inward.
//!
//! Grids built by [`build`], all on the level set's transform (voxel (i, j, k)
//! centred at (i, j, k) · h):
//!
//! * `surface`: level set of φ_w, narrow band of [`SURFACE_HALF_WIDTH`] voxels
//!   (inactive values ±3h by sign; the deep interior as inactive tiles of -3h);
//! * `density`: fog volume, the stone's share of each voxel,
//!   `clamp(1/2 - φ_w / h, 0, 1)`, the deep interior as active tiles of 1;
//! * one float grid per scalar field, and `Cd` (Vec3 linear albedo), active
//!   wherever `density > 0` inside the level set's band: the same extent along
//!   the whole surface, to the depth of the band.
//!
//! Memory follows the band (the surface), not the volume. Leaves are built in
//! parallel and inserted in the level set's leaf order: the same input gives
//! the same grids whatever the thread count.

use super::{Grid, GridClass, GridData, Leaf, Transform};
use crate::voxelize::LevelSet;
use glam::DVec3;
use rayon::prelude::*;

/// Half-width of the `surface` level set's narrow band, in voxels (OpenVDB's
/// default).
pub const SURFACE_HALF_WIDTH: f64 = 3.0;

/// A scalar field's name and the class its grid is written with.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldInfo {
    pub(crate) name: String,
    pub(crate) class: GridClass,
}

/// What a [`StoneFields`] source says about one world point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FieldSample {
    /// The erosion cut `c(p)` (world units; positive where the stone is
    /// gone), `None` where nothing eroded.
    pub(crate) cut: Option<f64>,
    /// One value per field of [`StoneFields::fields`].
    pub(crate) values: Vec<f32>,
    /// Linear RGB albedo.
    pub(crate) albedo: [f32; 3],
}

/// The weathered stone as fields over world space (metres).
pub trait StoneFields: Sync {
    /// The scalar fields, in the order of [`FieldSample::values`].
    fn fields(&self) -> Vec<FieldInfo>;
    /// The fields at world point `p` into `out` (its `values` resized to
    /// the number of fields).
    fn sample(&self, p: DVec3, out: &mut FieldSample);
}

/// The world grids of a weathered stone.
#[derive(Clone, Debug)]
pub struct WorldGrids {
    pub voxel_size: f64,
    pub(crate) density: Grid,
    pub(crate) surface: Grid,
    /// One per [`StoneFields::fields`], same order.
    pub(crate) fields: Vec<Grid>,
    /// `Cd`, the linear albedo.
    pub(crate) albedo: Grid,
}

impl WorldGrids {
    /// Every grid, in the order they are written: `density`, `surface`, the
    /// fields, `Cd`.
    pub fn into_grids(self) -> Vec<Grid> {
        let mut out = vec![self.density, self.surface];
        out.extend(self.fields);
        out.push(self.albedo);
        out
    }

    /// Every grid by reference, in [`WorldGrids::into_grids`] order.
    pub fn grids(&self) -> Vec<&Grid> {
        let mut out = vec![&self.density, &self.surface];
        out.extend(self.fields.iter());
        out.push(&self.albedo);
        out
    }
}

/// The leaves one level-set leaf gives.
struct Built {
    surface: Leaf<f32>,
    density: Option<Leaf<f32>>,
    fields: Vec<Option<Leaf<f32>>>,
    albedo: Option<Leaf<[f32; 3]>>,
}

/// The weathered value φ_w of a voxel: `max(φ₀, cut)`.
pub fn weathered_distance(phi0: f64, cut: Option<f64>) -> f64 {
    match cut {
        Some(c) => phi0.max(c),
        None => phi0,
    }
}

/// The world grids of `fields` on the band and interior of `level` (the
/// input's signed distance; its band must reach as deep as the fields are
/// to be written).
pub fn build<F: StoneFields>(level: &LevelSet, fields: &F) -> WorldGrids {
    let h = level.voxel_size;
    let transform = Transform::new(h, [0.0; 3]);
    let infos = fields.fields();
    let nf = infos.len();
    let bg = (SURFACE_HALF_WIDTH * h) as f32;
    let built: Vec<Built> = level
        .leaves
        .par_iter()
        .map(|src| {
            let mut out = Built {
                surface: Leaf::new(src.origin, bg),
                density: None,
                fields: vec![None; nf],
                albedo: None,
            };
            let mut sample = FieldSample {
                cut: None,
                values: vec![0.0; nf],
                albedo: [0.0; 3],
            };
            for n in 0..512 {
                let phi0 = src.values[n] as f64;
                let ijk = src.coord(n);
                if !src.is_on(n) {
                    // Beyond the input's band: only the sign is known.
                    if phi0 < 0.0 {
                        out.surface.values[n] = -bg;
                        let d = out
                            .density
                            .get_or_insert_with(|| Leaf::new(src.origin, 0.0));
                        d.set_on(n, 1.0);
                    }
                    continue;
                }
                let mut phi = phi0;
                if phi0 < 0.5 * h {
                    let p = DVec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * h;
                    fields.sample(p, &mut sample);
                    phi = weathered_distance(phi0, sample.cut);
                }
                let v = phi as f32;
                if v.abs() < bg {
                    out.surface.set_on(n, v);
                } else {
                    out.surface.values[n] = if v < 0.0 { -bg } else { bg };
                }
                let dens = (0.5 - phi / h).clamp(0.0, 1.0);
                if dens > 0.0 {
                    let d = out
                        .density
                        .get_or_insert_with(|| Leaf::new(src.origin, 0.0));
                    d.set_on(n, dens as f32);
                    for (f, slot) in out.fields.iter_mut().enumerate() {
                        let l = slot.get_or_insert_with(|| Leaf::new(src.origin, 0.0));
                        l.set_on(n, sample.values[f]);
                    }
                    let a = out
                        .albedo
                        .get_or_insert_with(|| Leaf::new(src.origin, [0.0; 3]));
                    a.set_on(n, sample.albedo);
                }
            }
            out
        })
        .collect();
    let mut density = Grid::new_float("density", GridClass::FogVolume, transform, 0.0);
    let mut surface = Grid::new_float("surface", GridClass::LevelSet, transform, bg);
    let mut grids: Vec<Grid> = infos
        .iter()
        .map(|i| Grid::new_float(&i.name, i.class, transform, 0.0))
        .collect();
    let mut albedo = Grid::new_vec3("Cd", GridClass::Unknown, transform, [0.0; 3]);
    for b in built {
        if let GridData::Float(t) = &mut surface.data {
            t.insert_leaf(b.surface);
        }
        if let (Some(l), GridData::Float(t)) = (b.density, &mut density.data) {
            t.insert_leaf(l);
        }
        for (g, l) in grids.iter_mut().zip(b.fields) {
            if let (Some(l), GridData::Float(t)) = (l, &mut g.data) {
                t.insert_leaf(l);
            }
        }
        if let (Some(l), GridData::Vec3(t)) = (b.albedo, &mut albedo.data) {
            t.insert_leaf(l);
        }
    }
    for &o in &level.interior_tiles {
        if let GridData::Float(t) = &mut surface.data {
            t.set_leaf_tile(o, -bg, false);
        }
        if let GridData::Float(t) = &mut density.data {
            t.set_leaf_tile(o, 1.0, true);
        }
    }
    WorldGrids {
        voxel_size: h,
        density,
        surface,
        fields: grids,
        albedo,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::voxelize::{level_set, Options};

    /// A unit cube's fields: one field equal to x; a cut removing x > 0.3.
    struct Cube {
        erode: bool,
    }
    impl StoneFields for Cube {
        fn fields(&self) -> Vec<FieldInfo> {
            vec![FieldInfo {
                name: "x".into(),
                class: GridClass::FogVolume,
            }]
        }
        fn sample(&self, p: DVec3, out: &mut FieldSample) {
            out.values.resize(1, 0.0);
            out.values[0] = p.x as f32;
            out.albedo = [0.5; 3];
            out.cut = self.erode.then_some(p.x - 0.3);
        }
    }

    fn cube() -> Mesh {
        crate::slab::cage::nets::tests_support::box_mesh(DVec3::splat(-0.5), DVec3::splat(0.5))
    }

    #[test]
    fn uneroded_surface_is_the_input_distance_and_cut_moves_it() {
        let mesh = cube();
        let options = Options {
            voxel_size: 0.05,
            half_width: 6.0,
            fill_interior: false,
        };
        let level = level_set(&mesh, &options).unwrap();
        for erode in [false, true] {
            let w = build(&level, &Cube { erode });
            let GridData::Float(s) = &w.surface.data else {
                panic!()
            };
            let GridData::Float(d) = &w.density.data else {
                panic!()
            };
            // (0.4, 0, 0) is inside the cube, 0.1 from its +x face; the cut
            // at x = 0.3 puts it 0.1 outside.
            let v = s.get([8, 0, 0]);
            let want = if erode { 0.1 } else { -0.1 };
            assert!((v - want).abs() < 1e-6, "{erode}: {v}");
            // Deep inside: density 1 (tile or voxel), field where the stone is.
            assert_eq!(d.get([0, 0, 0]), 1.0);
            let GridData::Float(x) = &w.fields[0].data else {
                panic!()
            };
            assert!((x.get([-8, 0, 0]) + 0.4).abs() < 1e-6);
            assert_eq!(x.probe([8, 0, 0]).1, !erode);
        }
    }
}
