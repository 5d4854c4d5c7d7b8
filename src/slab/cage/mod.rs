//! Cages of slabs around a mesh: automatic (a surface net of an offset of
//! the signed distance, sized to the requested slab count or size) or an
//! artist's quad mesh, extruded along smoothed normals.
//!
//! The paper (section 4.1) fits slabs with interactive tools; a batch
//! pipeline cannot, so the automatic cage is built as follows. Lengths: the
//! margin m and depth d are meters or a fraction of the bounding-box
//! diagonal (defaults 1.5 % and 3 %).
//!
//! 1. Shell: [`nets::surface_net`] of the level set φ = ℓ of the signed
//!    distance φ (exact distance, sign by the generalized winding number) on
//!    a grid of cell c, with ℓ = max(m, [`LEVEL_PER_CELL`] · c). For a slab
//!    count N the cell starts at √(A / N) (A the surface area) and is
//!    corrected by √(quads / N) until the count is within 10 % (at most six
//!    tries). A fine cage, whose cells are so small that the margin sets
//!    the level (0.75 c < m), is built again on nets and shells at
//!    ℓ = 0.75 c and then at [`FINE_LEVELS_PER_CELL`] (0.6 c, 0.5 c; the
//!    same c, so a few % fewer quads: a lower offset has less area), their
//!    outer ends then raised to the margin in step 6, and the cage that
//!    covers the most of the surface samples is kept (the earlier on a
//!    tie; the tries stop once one covers them all; `--json` reports the
//!    level kept as `shell_level`). A coarse
//!    cage (one shell, about 300 slabs) is built on the levels
//!    [`AUTO_LEVELS_PER_CELL`] (0.6 c and 0.5 c) as well, each net sized to
//!    the target again, and the cage that covers the most is kept (0.75 c
//!    on a tie): a lower shell follows notches, holes and the gaps between
//!    close parts that a higher one bridges, but its net also enters gaps
//!    it cannot line, and which wins depends on the mesh. The
//!    offset surface is smoother than the mesh (convex creases become
//!    cylinders, parts thinner than a cell fatten into the net instead
//!    of falling between its nodes), so a net at slab size follows it. We
//!    size the net directly rather than subdividing a coarser one with
//!    Catmull-Clark: a coarser net loses the thin parts for good.
//! 2. [`shell::split_pinches`] gives every fan of quads around a pinched net
//!    vertex its own vertex, and [`shell::fill_quad_holes`] closes the
//!    one-quad holes that splitting can leave where two sheets touched;
//!    [`shell::shell`] moves the vertices onto φ = ℓ and relaxes them along
//!    it; columns start along the shell's own area-weighted vertex normals
//!    (not the distance gradient, the direction to the closest point, which
//!    under a shell that bridges a valley or a hole points at its lips,
//!    where the columns then converge), averaged over the one-ring
//!    [`COLUMN_SMOOTHING`] times and turned to within 60° of every adjacent quad
//!    ([`shell::column_directions`]); [`shell::untangle`] moves the vertices
//!    of quads that still do not face their columns (the tuning record:
//!    docs/cage.md, sections "Columns along the shell's normals" and
//!    "Column smoothing").
//! 3. Columns: each runs from its shell vertex (the cage's surface point,
//!    outer extent 0) down along -n; a ray finds where it meets the mesh at t
//!    (a hit that does not lead inside, by the winding number, means a hole:
//!    t = ℓ), and it goes on by the depth d, limited by the local thickness
//!    (the medial axis, marched by closest points, or 0.45 of the distance to
//!    the next wall; `inner_limit`). Its inner end may then be relaxed
//!    along the level set it ends on (`inner::relax`), and the column
//!    becomes the segment from the shell vertex to the relaxed end: columns
//!    bend apart where they converge. By default ([`Relaxation::Auto`]) a
//!    coarse cage (about 300 slabs) is built through steps 4 to 6
//!    unrelaxed and relaxed 10 and 20 rounds ([`AUTO_ROUNDS`]) on each of
//!    its three shells (nine cages in all; fewer once one covers every
//!    sample, since no later one can cover more), and the one that covers the most
//!    of the samples is kept; `slabs --relax-columns R` asks for exactly R
//!    rounds (on each shell) (docs/cage.md, sections "Relaxation of the
//!    inner ends" and "Rounds of relaxation tried").
//! 4. Validity first ([`repair::make_valid`]): slabs inverted at a check
//!    point (scaled Jacobian ≤ 0.02 on a lattice through the voxel centres
//!    nearest the corners) or overlapping another have their extents moved
//!    30 % of the way towards the stretch of column around the surface
//!    crossing (t ± t/4), then towards the shell quad itself, which is valid
//!    whenever it faces its columns. No slab is left inverted or
//!    overlapping.
//! 5. Coverage ([`repair::raise_for_coverage`], up to [`COVERAGE_ROUNDS`]
//!    rounds on four samples per triangle, then up to
//!    [`FINER_COVERAGE_ROUNDS`] on the measure's finer samples of large
//!    triangles, `CoverSamples`): surface samples outside every slab raise the extents of the
//!    nearest quad's vertices past them, up to the column's reach (3 d or
//!    15 % of the diagonal, whichever is more, either way); a raise that
//!    would invert a slab or make two overlap is taken back (overlaps are
//!    looked for from the lattices of the raised slabs and of their
//!    neighbours, [`crate::slab::index::overlapping_pairs_around`]: a grown slab can
//!    swallow a neighbour's lattice points while none of its own lies in
//!    that neighbour, and an overlap missed there is found only by the
//!    final check, which shrinks the slabs and loses what they covered). A
//!    sample that lies within the extents of all four columns of the quad
//!    nearest it on the cage's surface (beside its slab) raises instead the
//!    slab around that quad's corners that holds it in (u, v)
//!    ([`repair::holding_quad`]). The thickness limits bound only the
//!    initial depth: as bounds on the raises they would keep slabs out of
//!    surface they can cover validly (the tuning record: docs/cage.md,
//!    sections "Overlaps seen from the neighbours", "Holding quad",
//!    "Thickness limits and the raises" and "Raises towards the finer
//!    samples").
//! 6. Tightening ([`repair::tighten`]): the outer end of every column comes
//!    down to the margin m above where it meets the surface, wherever that
//!    keeps every slab valid and every covered sample covered, so that slabs
//!    hug flat faces although the shell stood ℓ above them; on a shell below
//!    the margin it goes up to it on the same terms. A last
//!    [`repair::make_valid`] on the measures' lattice ([`FINAL_CHECK`]³);
//!    what it leaves inverted or overlapping, or has shrunk to no thickness
//!    ([`repair::degenerate`]), is left out of the cage with a warning
//!    ([`repair::remove_slabs`]; `--json`'s `removed_slabs`; what this
//!    leaves out on the shared meshes: docs/cage.md, section "Degenerate
//!    slabs left out").
//!
//! Which surface must be covered: what bounds the solid and faces air
//! connected to the outside ([`crate::slab::index::exposed_samples`]). Sheets buried in
//! the solid and the walls of sealed pockets (the flat voids between the
//! chess rook's stacked parts, a quarter of its area) are left out and
//! reported apart (`buried_area`, `sealed_area`).
//!
//! What this does not reach: surface deeper under the shell than a valid
//! single layer of slabs can reach at the requested slab size. At about
//! 300 slabs most uncovered samples lie under the inner face of the slab
//! nearest them (w < 0; the Utah teapot's kept cage also leaves some above
//! the outer face, at the spout's tip), farther under it than a valid raise
//! reaches, where the straight columns converge below a shell that bridges
//! a feature smaller than a cell: the bunny's ears (thinner than a cell and close
//! together, they share one fattened shell; the misses are on their cupped
//! sides and where they meet the head), the Utah teapot's handle hole and
//! the gap under its spout (slabs fill them from both sides and stop short
//! of meeting), the USD teapot's lid ring. Finer slabs reach most of that
//! (on spot, only the lower fine shells do: on the 0.75-cell one the raises
//! of its ears' slabs and its head's overlap where they meet), but not the
//! teapots' lid ring gaps and the curves where spout and handle run into
//! the body (the body's sheet goes on inside them, and the thickness limits
//! take it for a wall), nor all of fandisk's concave corners, nor the chess
//! rook's crenellations' inner corners (there a fine cage covers less of
//! the rook than one of about 300 slabs; the figures: docs/cage.md, section
//! "What the cage does not reach").
//! `stoneweather slabs --json` reports the covered fraction, and a .usda
//! cage marks the uncovered samples (`/Cage/uncovered`). Where the count
//! matters less than the coverage, `covering` builds the cage again with
//! more slabs until it covers a goal (`--coverage`; docs/cage.md, section
//! "Coverage-driven slab count").
//!
//! An artist's cage skips steps 1 to 3: its vertices stay where the artist
//! put them, normals are the area-weighted quad normals smoothed twice, and
//! the extents are the requested ones within the thickness limits.

mod artist_cage;
mod automatic_cage;
pub(crate) mod covering;
mod extrude;
pub(crate) mod inner;
pub mod nets;
pub(crate) mod options;
pub mod repair;
pub(crate) mod samples;
pub mod shell;
pub mod tuning;

pub use artist_cage::{artist, artist_with};
pub use automatic_cage::{automatic, automatic_with};
pub(crate) use nets::QuadMesh;
pub use options::{
    CageOptions, Length, Relaxation, Target, DEFAULT_DEPTH, DEFAULT_MARGIN, DEFAULT_SLABS,
};
pub(crate) use samples::CoverSamples;
pub use tuning::*;

use super::geometry::Slab;
use crate::mesh::Mesh;
use crate::num::Num;
use glam::DVec3;

/// Most slabs a cage may have.
pub const MAX_SLABS: u32 = 200_000;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CageError {
    #[error("the mesh has no triangles")]
    Empty,
    #[error("the mesh has zero extent")]
    Flat,
    /// A slab count asked for outside 1 to [`MAX_SLABS`].
    #[error("--slabs {0}: expected 1 to {MAX_SLABS} slabs")]
    Count(u32),
    /// An artist's cage of more quads than a cage may have slabs.
    #[error("{0} quads, more than the {MAX_SLABS} slabs a cage may have")]
    TooManyQuads(usize),
    /// A length (`what` the option that gave it: `--depth`, `--margin`,
    /// `--slab-size`) that is not positive and finite.
    #[error("{what} {}: expected a positive finite length", Num(*value))]
    Length { what: &'static str, value: f64 },
    /// A depth or margin as a fraction of the diagonal over [`MAX_FRACTION`].
    #[error("{what} {}% of the diagonal: at most {}%", Num(*percent), Num(100.0 * MAX_FRACTION))]
    Fraction { what: &'static str, percent: f64 },
    /// A depth or margin in meters over [`MAX_FRACTION`] of the diagonal,
    /// `max` meters on this mesh.
    #[error("{what} {} m: more than half the bounding-box diagonal; at most {} m ({}%) on this mesh", Num(*value), Num(*max), Num(100.0 * MAX_FRACTION))]
    Meters {
        what: &'static str,
        value: f64,
        max: f64,
    },
    /// A slab count or size that makes a net of more than [`MAX_SLABS`]
    /// quads (or a grid too large to make it on).
    #[error("{target}: too fine for this mesh, over the {MAX_SLABS} slabs a cage may have")]
    TooFine { target: Target },
    #[error("coverage goal {}: expected a fraction above 0 and at most 1", Num(*.0))]
    Goal(f64),
    #[error("the surface net found no surface (is the mesh smaller than one cell?)")]
    NoSurface,
    #[error("cage quad {quad} has vertex index {index} out of range ({vertices} vertices)")]
    QuadIndex {
        quad: usize,
        index: u32,
        vertices: usize,
    },
}

/// An extruded cage: the surface quads, one normal and two extents per vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct Cage {
    pub surface: QuadMesh,
    pub normals: Vec<DVec3>,
    /// Depth below the surface per vertex, meters.
    pub inner: Vec<f64>,
    /// Margin above the surface per vertex, meters.
    pub outer: Vec<f64>,
    /// Repair rounds used.
    pub repair_rounds: u32,
    /// The automatic cage's shell level above the surface, meters (`None`
    /// for an artist's cage).
    pub(crate) shell_level: Option<f64>,
    /// Where the slabs are (their surface quads' centres) that the repair
    /// could not make valid (no thickness left, their quads not facing
    /// their columns) and left out ([`repair::remove_slabs`]).
    pub(crate) removed: Vec<DVec3>,
    /// Rounds of relaxation of the inner ends in the cage kept (0 for an
    /// artist's cage).
    pub(crate) relax_columns: u32,
    /// The fraction of the area of the surface facing air that lies inside
    /// the slabs, on the samples `stoneweather slabs` measures it on (its
    /// `surface_coverage`: four per triangle, more on large ones;
    /// [`CoverSamples`]): what the automatic cage is chosen by.
    pub(crate) covered: f64,
}

impl Cage {
    pub fn inner_point(&self, v: usize) -> DVec3 {
        self.surface.positions[v] - self.normals[v] * self.inner[v]
    }
    pub fn outer_point(&self, v: usize) -> DVec3 {
        self.surface.positions[v] + self.normals[v] * self.outer[v]
    }

    /// One slab per quad: w = 0 on the inner shell, 1 on the outer.
    pub fn slabs(&self) -> Vec<Slab> {
        self.surface
            .quads
            .iter()
            .map(|q| {
                let inner = q.map(|v| self.inner_point(v as usize));
                let outer = q.map(|v| self.outer_point(v as usize));
                Slab::from_shells(inner, outer)
            })
            .collect()
    }
}

/// Checks a depth or margin (`what`, the option that gives it) on a mesh
/// of bounding-box diagonal `diagonal`: positive, finite and at most
/// [`MAX_FRACTION`] of the diagonal, in meters or as a fraction.
fn check_length(what: &'static str, l: Length, diagonal: f64) -> Result<(), CageError> {
    let value = match l {
        Length::Meters(v) | Length::Fraction(v) => v,
    };
    if !(value.is_finite() && value > 0.0) {
        return Err(CageError::Length { what, value });
    }
    match l {
        Length::Fraction(f) if f > MAX_FRACTION => Err(CageError::Fraction {
            what,
            percent: 100.0 * value,
        }),
        Length::Meters(m) if m > MAX_FRACTION * diagonal => Err(CageError::Meters {
            what,
            value: m,
            max: MAX_FRACTION * diagonal,
        }),
        _ => Ok(()),
    }
}

/// Checks what the automatic cage of `mesh` is asked for before any of
/// it is built: the depth and margin (positive, finite, at most
/// [`MAX_FRACTION`] of the diagonal, in meters or as a fraction), the slab count
/// (1 to [`MAX_SLABS`]) or size (positive, and not so small that the
/// mesh's area holds over four times [`MAX_SLABS`] of its squares).
/// [`automatic`] checks the same first; a caller with other work to do
/// before the cage (the coverage samples) checks here to refuse at once.
pub fn check_options(mesh: &Mesh, options: &CageOptions) -> Result<(), CageError> {
    let (area, lo, hi) = measure(mesh)?;
    check_lengths(options, (hi - lo).length())?;
    match options.target {
        Target::Count(n) if n == 0 || n > MAX_SLABS => Err(CageError::Count(n)),
        Target::Size(s) if !(s.is_finite() && s > 0.0) => Err(CageError::Length {
            what: "--slab-size",
            value: s,
        }),
        Target::Size(s) if area / (s * s) > 4.0 * MAX_SLABS as f64 => Err(CageError::TooFine {
            target: options.target,
        }),
        _ => Ok(()),
    }
}

/// Checks the depth and margin of `options` (the options `--depth` and
/// `--margin` give them) on a mesh of bounding-box diagonal `diagonal`.
fn check_lengths(options: &CageOptions, diagonal: f64) -> Result<(), CageError> {
    check_length("--depth", options.depth, diagonal)?;
    check_length("--margin", options.margin, diagonal)
}

/// The largest depth or margin as a fraction of the bounding-box diagonal:
/// half of it reaches the middle of any mesh.
pub const MAX_FRACTION: f64 = 0.5;

/// Surface area and bounding-box diagonal.
fn measure(mesh: &Mesh) -> Result<(f64, DVec3, DVec3), CageError> {
    let (lo, hi) = mesh.bounds().ok_or(CageError::Empty)?;
    let area = mesh.surface_area();
    if !((hi - lo).length() > 0.0) || !(area > 0.0) {
        return Err(CageError::Flat);
    }
    Ok((area, lo, hi))
}

/// Warns of the slabs the kept cage left out, once (candidates that were
/// not kept stay quiet).
fn warn_removed(cage: Cage) -> Cage {
    if !cage.removed.is_empty() {
        let at: Vec<String> = cage
            .removed
            .iter()
            .take(3)
            .map(|c| format!("({:.4}, {:.4}, {:.4})", c.x, c.y, c.z))
            .collect();
        tracing::warn!(
            "{} of the cage's slabs could not be made valid without shrinking them to \
             no thickness, and are left out; at {}{}",
            cage.removed.len(),
            at.join(", "),
            if cage.removed.len() > 3 { ", ..." } else { "" }
        );
    }
    cage
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_and_targets_are_checked() {
        assert_eq!(Length::Fraction(0.5).meters(4.0), 2.0);
        assert!(check_length("--depth", Length::Meters(-1.0), 4.0).is_err());
        assert!(check_length("--depth", Length::Fraction(f64::NAN), 4.0).is_err());
        assert!(matches!(
            check_length("--depth", Length::Fraction(5.0), 4.0),
            Err(CageError::Fraction { .. })
        ));
        assert!(check_length("--depth", Length::Fraction(0.5), 4.0).is_ok());
        // Meters go as far as the fraction does: half the diagonal.
        assert!(check_length("--margin", Length::Meters(2.0), 4.0).is_ok());
        let far = check_length("--margin", Length::Meters(1e9), 4.0).unwrap_err();
        assert_eq!(
            far.to_string(),
            "--margin 1e9 m: more than half the bounding-box diagonal; at most 2 m (50%) on this mesh"
        );
        assert_eq!(
            CageError::TooFine {
                target: Target::Size(0.01622664374193047)
            }
            .to_string(),
            "--slab-size 0.0162266 m: too fine for this mesh, over the 200000 slabs a cage may have"
        );
    }
}
