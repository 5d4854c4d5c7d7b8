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
//!    along the level set it ends on ([`inner::relax`]), and the column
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
//!    triangles, [`CoverSamples`]): surface samples outside every slab raise the extents of the
//!    nearest quad's vertices past them, up to the column's reach (3 d or
//!    15 % of the diagonal, whichever is more, either way); a raise that
//!    would invert a slab or make two overlap is taken back (overlaps are
//!    looked for from the lattices of the raised slabs and of their
//!    neighbours, [`index::overlapping_pairs_around`]: a grown slab can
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
//! connected to the outside ([`index::exposed_samples`]). Sheets buried in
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
//! matters less than the coverage, [`covering`] builds the cage again with
//! more slabs until it covers a goal (`--coverage`; docs/cage.md, section
//! "Coverage-driven slab count").
//!
//! An artist's cage skips steps 1 to 3: its vertices stay where the artist
//! put them, normals are the area-weighted quad normals smoothed twice, and
//! the extents are the requested ones within the thickness limits.

pub mod covering;
pub mod inner;
pub mod nets;
pub mod repair;
pub mod shell;

pub use nets::QuadMesh;

use super::geometry::Slab;
use super::index;
use crate::mesh::{Bvh, Mesh, WindingNumber};
use glam::DVec3;
use rayon::prelude::*;

/// A length in meters or as a fraction of the mesh's bounding-box diagonal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    Meters(f64),
    Fraction(f64),
}

impl Length {
    pub fn meters(self, diagonal: f64) -> f64 {
        match self {
            Length::Meters(m) => m,
            Length::Fraction(f) => f * diagonal,
        }
    }
}

/// How many slabs the automatic cage aims for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// About this many slabs.
    Count(u32),
    /// Slabs about this wide along the surface, meters.
    Size(f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CageOptions {
    pub target: Target,
    /// Inner depth below the surface (default 3 % of the diagonal).
    pub depth: Length,
    /// Outer margin above the surface (default 1.5 % of the diagonal).
    pub margin: Length,
    /// Lattice n³ on which overlaps are checked while repairing (default 6;
    /// inversion is checked at the points of [`repair::halves`], and the
    /// finished cage on [`FINAL_CHECK`]³).
    pub check_resolution: u32,
    /// Relaxation of the automatic cage's inner ends ([`inner::relax`];
    /// default [`Relaxation::Auto`]).
    pub inner_relaxation: Relaxation,
}

/// How the automatic cage's inner column ends are relaxed ([`inner::relax`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Relaxation {
    /// Where the shells stand above the margin (about 300 slabs: 0.75, 0.6
    /// and 0.5 cell), the cage is built on each with each count of
    /// [`AUTO_ROUNDS`] (0, unrelaxed, first), and the one that covers the
    /// most of the measure's samples ([`CoverSamples`]) is kept (a tie keeps the earlier). A
    /// fine cage, built on up to four shells, is not relaxed: there
    /// relaxation loses.
    Auto,
    /// Exactly this many rounds on every shell (0: none).
    Rounds(u32),
}

/// Rounds of relaxation [`Relaxation::Auto`] tries on each shell, in this
/// order (a tie keeps the earlier). Which count covers the most depends on
/// the mesh, and each of these is the one kept on some shared mesh at the
/// default 300 slabs. Coverage against the rounds is not smooth, so more
/// counts would mostly pick the luckiest, each for one more build per
/// shell; 15 and 30 rounds, tried as well, beat these three on one mesh
/// only (fandisk), which 20 rounds cover entirely (the tuning record, with
/// the coverage of every candidate: docs/cage.md, section "Rounds of
/// relaxation tried").
pub const AUTO_ROUNDS: [u32; 3] = [0, 10, 20];

/// Lower shell levels, in net cells, on which [`automatic`] also builds a
/// coarse cage (one whose level [`LEVEL_PER_CELL`] cells is above the
/// margin), keeping the one that covers the most of the measure's samples
/// (ties keep the earlier, so [`LEVEL_PER_CELL`] first). A lower shell
/// follows notches, holes and the gaps between close parts that a higher
/// one bridges, but its net also enters gaps it cannot line, and which wins
/// depends on the mesh. The net is sized to the target on each shell, so
/// the slab count changes a little. A shell whose level would fall under
/// the margin is skipped (the tuning record: docs/cage.md, section "Coarse
/// cages on lower shells").
pub const AUTO_LEVELS_PER_CELL: [f64; 2] = [0.6, 0.5];

/// Lower shell levels, in net cells, on which [`automatic`] also builds a
/// fine cage (one whose margin is above [`LEVEL_PER_CELL`] cells), after
/// the margin's shell and the one at [`LEVEL_PER_CELL`], on the same net
/// cell (so a few % fewer quads on each: a lower offset has less area),
/// keeping the one that covers the most of the measure's samples (ties keep
/// the earlier) and stopping once one covers them all; a shell whose net
/// cannot be built is skipped. A lower shell follows the grooves and the
/// junctions (spot's ears into its head, fandisk's concave corners) into
/// which the columns of a higher one converge; which level covers the most
/// depends on the mesh (the tuning record: docs/cage.md, section "Fine
/// cages on lower shells").
pub const FINE_LEVELS_PER_CELL: [f64; 2] = [0.6, 0.5];

impl Default for CageOptions {
    fn default() -> Self {
        CageOptions {
            target: Target::Count(300),
            depth: Length::Fraction(0.03),
            margin: Length::Fraction(0.015),
            check_resolution: 6,
            inner_relaxation: Relaxation::Auto,
        }
    }
}

/// Most slabs a cage may have.
pub const MAX_SLABS: u32 = 200_000;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CageError {
    #[error("the mesh has no triangles")]
    Empty,
    #[error("the mesh has zero extent")]
    Flat,
    #[error("slab count {0} must be between 1 and {MAX_SLABS}")]
    Count(u32),
    #[error("{what} {value} must be a positive finite length")]
    Length { what: &'static str, value: f64 },
    #[error("slab size {size} m is too small for this mesh (over {MAX_SLABS} slabs)")]
    TooFine { size: f64 },
    #[error("coverage goal {0} must be a fraction above 0 and at most 1")]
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
    pub shell_level: Option<f64>,
    /// Where the slabs are (their surface quads' centres) that the repair
    /// could not make valid (no thickness left, their quads not facing
    /// their columns) and left out ([`repair::remove_slabs`]).
    pub removed: Vec<DVec3>,
    /// Rounds of relaxation of the inner ends in the cage kept (0 for an
    /// artist's cage).
    pub relax_columns: u32,
    /// The fraction of the area of the surface facing air that lies inside
    /// the slabs, on the samples `stoneweather slabs` measures it on (its
    /// `surface_coverage`: four per triangle, more on large ones;
    /// [`CoverSamples`]): what the automatic cage is chosen by.
    pub covered: f64,
}

/// The fraction of the surface facing air a cage may leave outside its
/// slabs before the pipelines warn (the slab issue's goal: coverage 1 to
/// 1e-4).
pub const COVERAGE_GOAL: f64 = 1e-4;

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

fn check_length(what: &'static str, l: Length) -> Result<(), CageError> {
    let value = match l {
        Length::Meters(v) | Length::Fraction(v) => v,
    };
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CageError::Length { what, value })
    }
}

/// Surface area and bounding-box diagonal.
fn measure(mesh: &Mesh) -> Result<(f64, DVec3, DVec3), CageError> {
    let (lo, hi) = mesh.bounds().ok_or(CageError::Empty)?;
    let area = mesh.surface_area();
    if !((hi - lo).length() > 0.0) || !(area > 0.0) {
        return Err(CageError::Flat);
    }
    Ok((area, lo, hi))
}

/// The automatic cage of `mesh`.
pub fn automatic(mesh: &Mesh, options: &CageOptions) -> Result<Cage, CageError> {
    automatic_from(mesh, options, None)
}

/// [`automatic`], choosing between candidates by the `samples` of `mesh`
/// made already ([`CoverSamples::new`]).
pub fn automatic_with(
    mesh: &Mesh,
    options: &CageOptions,
    samples: &CoverSamples,
) -> Result<Cage, CageError> {
    automatic_from(mesh, options, Some(samples))
}

fn automatic_from(
    mesh: &Mesh,
    options: &CageOptions,
    given: Option<&CoverSamples>,
) -> Result<Cage, CageError> {
    check_length("depth", options.depth)?;
    check_length("margin", options.margin)?;
    let (area, lo, hi) = measure(mesh)?;
    let diagonal = (hi - lo).length();
    let margin = options.margin.meters(diagonal);
    let bvh = Bvh::new(mesh);
    let winding = WindingNumber::new(&bvh);
    // The shell's level: the margin, but at least `per_cell` cells, so that
    // parts thinner than a cell (the bunny's ears) fatten into the net
    // instead of falling between its grid nodes.
    let level_for = |cell: f64, per_cell: f64| margin.max(per_cell * cell);
    let net_at = |cell: f64, level: f64| {
        nets::surface_net(&bvh, &winding, lo, hi, cell, level)
            .ok_or(CageError::TooFine { size: cell })
    };
    let checked = |net: QuadMesh| {
        if net.quads.is_empty() {
            return Err(CageError::NoSurface);
        }
        if net.quads.len() > MAX_SLABS as usize {
            return Err(CageError::TooFine {
                size: (area / net.quads.len() as f64).sqrt(),
            });
        }
        Ok(net)
    };
    // The net sized to the target, on the level `per_cell` cells up.
    let fit = |per_cell: f64| -> Result<(QuadMesh, f64), CageError> {
        let (net, cell) = match options.target {
            Target::Count(n) => {
                if n == 0 || n > MAX_SLABS {
                    return Err(CageError::Count(n));
                }
                let mut cell = (area / n as f64).sqrt();
                let mut best: Option<(QuadMesh, f64)> = None;
                for _ in 0..6 {
                    let net = net_at(cell, level_for(cell, per_cell))?;
                    let q = net.quads.len() as f64;
                    let err = |m: &QuadMesh| (m.quads.len() as f64 / n as f64).ln().abs();
                    let done = q > 0.0 && (q / n as f64 - 1.0).abs() <= 0.1;
                    if best.as_ref().is_none_or(|b| err(&net) < err(&b.0)) {
                        best = Some((net, cell));
                    }
                    if done {
                        break;
                    }
                    cell *= if q > 0.0 {
                        (q / n as f64).sqrt().clamp(0.5, 2.0)
                    } else {
                        0.5
                    };
                }
                best.ok_or(CageError::NoSurface)?
            }
            Target::Size(s) => {
                if !(s.is_finite() && s > 0.0) {
                    return Err(CageError::Length {
                        what: "slab size",
                        value: s,
                    });
                }
                if area / (s * s) > 4.0 * MAX_SLABS as f64 {
                    return Err(CageError::TooFine { size: s });
                }
                (net_at(s, level_for(s, per_cell))?, s)
            }
        };
        Ok((checked(net)?, cell))
    };
    let (net, cell) = fit(LEVEL_PER_CELL)?;
    let depth = options.depth.meters(diagonal);
    let samples = CoverSamples::given_or_made(given, mesh, &bvh, diagonal);
    let fine = LEVEL_PER_CELL * cell < margin;
    let rounds: &[u32] = match options.inner_relaxation {
        Relaxation::Rounds(r) => &[r],
        Relaxation::Auto if fine => &[0],
        Relaxation::Auto => &AUTO_ROUNDS,
    };
    let shell_of = |net: QuadMesh, level: f64| {
        from_net(
            &bvh, &winding, net, level, margin, depth, diagonal, &samples, options, rounds,
        )
    };
    let level = level_for(net_cell(&net), LEVEL_PER_CELL);
    let mut cage = shell_of(net, level);
    // A fine cage (cells so small that the margin sets the level) is also
    // built on shells at LEVEL_PER_CELL and FINE_LEVELS_PER_CELL cells, on
    // the same net cell, with the margin kept by raising the outer ends. A
    // coarse cage is also built on the lower shells of AUTO_LEVELS_PER_CELL,
    // each net sized to the target again. Either way the one that covers
    // the most is kept (ties keep the earlier), and a shell whose net cannot
    // be made (none, or too fine), or a coarse one whose level would fall
    // under the margin, is skipped. See `LEVEL_PER_CELL`,
    // `FINE_LEVELS_PER_CELL` and `AUTO_LEVELS_PER_CELL` for why.
    let lower: Vec<f64> = if fine {
        std::iter::once(LEVEL_PER_CELL)
            .chain(FINE_LEVELS_PER_CELL)
            .collect()
    } else {
        AUTO_LEVELS_PER_CELL.to_vec()
    };
    for per_cell in lower {
        if cage.covered >= 1.0 {
            break;
        }
        let shell = if fine {
            net_at(cell, per_cell * cell)
                .and_then(checked)
                .ok()
                .map(|net| (per_cell * net_cell(&net), net))
        } else {
            fit(per_cell)
                .ok()
                .filter(|&(_, cell)| per_cell * cell >= margin)
                .map(|(net, _)| (level_for(net_cell(&net), per_cell), net))
        };
        let Some((level, net)) = shell else {
            continue;
        };
        let other = shell_of(net, level);
        keep_better(&mut cage, other, format_args!("shell at {level:.3e} m"));
    }
    Ok(warn_removed(cage))
}

/// The cage on `net` with its shell at `level` above the surface (steps 2
/// to 6 of the module's doc); `margin` is the outer margin asked for. With
/// more than one count of relaxation `rounds`, a cage is built for each
/// and the one that covers the most of `samples` is kept (the first of
/// equals). Returns it with the share of `samples` it covers
/// ([`covered_area`]).
#[allow(clippy::too_many_arguments)]
fn from_net(
    bvh: &Bvh,
    winding: &WindingNumber,
    net: QuadMesh,
    level: f64,
    margin: f64,
    depth: f64,
    diagonal: f64,
    samples: &CoverSamples,
    options: &CageOptions,
    rounds: &[u32],
) -> Cage {
    let (net, holes) = shell::fill_quad_holes(shell::split_pinches(net));
    tracing::debug!("{holes} one-quad holes in the net filled");
    let (mut outer_shell, _gradient) = shell::shell(bvh, winding, net, level, 3);
    let mut normals = shell::column_directions(
        &outer_shell,
        &vertex_normals(&outer_shell),
        COLUMN_SMOOTHING,
        0.5,
    );
    let tangled = shell::untangle(bvh, winding, &mut outer_shell, &mut normals, level, 20);
    tracing::debug!("{tangled} shell quads do not face their columns");
    let columns_along =
        |n: &[DVec3]| columns(bvh, winding, &outer_shell, n, level, depth, diagonal);
    let first = columns_along(&normals);
    let build = |r: u32| {
        // Relax the columns' inner ends along their levels (bending the
        // columns away from where they crowd), then find where the new
        // columns meet the surface and how far they may reach.
        let relaxed;
        let (normals, cols) = if r > 0 {
            let (n, ends) = inner::relax(
                bvh,
                winding,
                &outer_shell,
                &normals,
                &first.inner,
                &first.crossing,
                r,
            );
            let mut cols = columns_along(&n);
            cols.inner = ends;
            relaxed = cols;
            (n, &relaxed)
        } else {
            (normals.clone(), &first)
        };
        let outer = vec![0.0; cols.inner.len()];
        let mut cage = extrude(
            outer_shell.clone(),
            normals,
            (cols.inner.clone(), outer, cols.limits.clone()),
            Some(&cols.core),
            Some(Tighten {
                crossing: &cols.crossing,
                margin,
                raise: level < margin,
            }),
            samples,
            options,
        );
        cage.shell_level = Some(level);
        cage.relax_columns = r;
        cage
    };
    let mut best = build(rounds.first().copied().unwrap_or(0));
    for &r in rounds.iter().skip(1) {
        if best.covered >= 1.0 {
            // Every sample is covered: no later cage can cover more.
            break;
        }
        keep_better(&mut best, build(r), format_args!("relaxation {r}"));
    }
    best
}

/// Puts `other` in `best` if it covers more of the measure's samples
/// ([`Cage::covered`]; a tie keeps `best`, the earlier). `what` names
/// `other` in the debug log.
fn keep_better(best: &mut Cage, other: Cage, what: std::fmt::Arguments) {
    tracing::debug!(
        "{what}: covers {:.6} against {:.6}",
        other.covered,
        best.covered
    );
    if other.covered > best.covered {
        *best = other;
    }
}

/// The fraction of the samples' area that lies inside the cage's slabs
/// ([`index::coverage`], which sums in sample order: the same bits whatever
/// the thread count, so the choice between two shells is deterministic).
fn covered_area(cage: &Cage, samples: &[(DVec3, f64)]) -> f64 {
    let slabs = cage.slabs();
    index::coverage(&index::SlabIndex::new(&slabs), samples).0
}

/// Where [`extrude`] brings the outer ends to the margin ([`repair::tighten`]).
struct Tighten<'a> {
    /// Where each column meets the surface, below its shell vertex.
    crossing: &'a [f64],
    /// The outer margin asked for, meters.
    margin: f64,
    /// Raise outer ends that stand lower than the margin, too.
    raise: bool,
}

/// The columns of a shell ([`columns`]).
struct Columns {
    /// Inner extent per vertex (below the shell vertex), meters.
    inner: Vec<f64>,
    /// (inner, outer) limits for the coverage repair.
    limits: Vec<(f64, f64)>,
    /// The stretch that must stay inside the slab: (inner, outer) extents a
    /// quarter of the way to the surface either side of the crossing.
    core: Vec<(f64, f64)>,
    /// Where the column meets the surface, below the shell vertex.
    crossing: Vec<f64>,
}

/// Each column runs from its shell vertex o (the cage's surface point,
/// outer extent 0) down along -n, through the mesh where a ray meets it (or
/// `level` below o where it passes through a hole), and on into the solid
/// up to the inner `depth` and the local thickness.
fn columns(
    bvh: &Bvh,
    winding: &WindingNumber,
    shell: &QuadMesh,
    normals: &[DVec3],
    level: f64,
    depth: f64,
    diagonal: f64,
) -> Columns {
    let reach_in = (3.0 * depth).max(0.15 * diagonal);
    let reach_out = (3.0 * level).max(0.15 * diagonal);
    let limits: Vec<(f64, f64, f64, f64)> = shell
        .positions
        .par_iter()
        .zip(normals)
        .map(|(&o, &n)| {
            // A hit that does not lead inside (by the winding number just
            // past it) means the column went in through a hole or along a
            // sheet: it then counts as meeting the surface at the level.
            let t = bvh
                .closest_hit(o, -n, 0.0, level + reach_in)
                .filter(|h| winding.inside(o - n * (h.t + 1e-4 * level)))
                .map_or(level, |h| h.t.max(0.25 * level));
            let base = o - n * t;
            let below = inner_limit(bvh, base, n, reach_in);
            (t + reach_in, reach_out, t + depth.min(below), t)
        })
        .collect();
    Columns {
        inner: limits.iter().map(|l| l.2).collect(),
        // The stretch of each column that must stay inside its slab for the
        // surface to be covered: a quarter of the way to the surface either
        // side of where the column meets it.
        core: limits.iter().map(|l| (1.25 * l.3, -0.75 * l.3)).collect(),
        crossing: limits.iter().map(|l| l.3).collect(),
        limits: limits.iter().map(|l| (l.0, l.1)).collect(),
    }
}

/// Lattice n³ on which the finished cage is checked for inversion and
/// overlaps (as `stoneweather slabs` measures it).
pub const FINAL_CHECK: u32 = 8;

/// Most rounds of raising extents towards uncovered surface samples.
pub const COVERAGE_ROUNDS: u32 = 24;

/// Most rounds of raising extents towards the measure's samples that lie
/// outside every slab, after the [`COVERAGE_ROUNDS`] driven by four samples
/// per triangle, where large triangles are sampled finer ([`CoverSamples`]).
/// A trade of coverage for time: each round costs about as much as one of
/// [`COVERAGE_ROUNDS`], and past eight only some meshes gain (the tuning
/// record: docs/cage.md, section "Raises towards the finer samples").
pub const FINER_COVERAGE_ROUNDS: u32 = 8;

/// The shell's level is at least this many net cells above the surface.
///
/// At fine sizes the margin (1.5 % of the diagonal by default) is many
/// cells, and a shell at the margin bridges every notch and groove
/// narrower than twice that: the columns under the bridge converge, and
/// the slabs there must stop short of the surface, or are repaired down to
/// nothing (slabs of no extent along one axis). A shell at this many cells
/// follows the notches, but its net also enters gaps it cannot line (the
/// lid gaps of the teapots), so a fine cage is built on both (and on the
/// lower [`FINE_LEVELS_PER_CELL`]) and keeps the one that covers the most,
/// for about twice the time of one shell. At about 300 slabs 0.75 cell is
/// above the margin on every shared mesh, so there is one shell at that
/// level, and the lower ones of [`AUTO_LEVELS_PER_CELL`] are tried as well
/// (the tuning record: docs/cage.md, section "Shell level per cell").
pub const LEVEL_PER_CELL: f64 = 0.75;

/// Rounds of one-ring averaging of the automatic cage's column directions
/// ([`shell::column_directions`]), starting from the shell's vertex
/// normals. Too few rounds and neighbouring columns follow every turn of
/// their start directions, so they cross soon below the surface, where
/// deepening a slab past a sample inverts it or a neighbour; too many and
/// the slabs lean, leaving gaps beside them. Three rounds cover the most,
/// or nearly so, on every shared mesh (the tuning record: docs/cage.md,
/// section "Column smoothing").
pub const COLUMN_SMOOTHING: u32 = 3;

/// The cell size a net was made at: its median edge length (a net's edges
/// run about one cell).
fn net_cell(net: &QuadMesh) -> f64 {
    let e: Vec<f64> = net
        .quads
        .iter()
        .flat_map(|q| (0..4).map(move |k| (q[k], q[(k + 1) % 4])))
        .map(|(a, b)| net.positions[a as usize].distance(net.positions[b as usize]))
        .collect();
    super::median(e)
}

/// The artist's cage `quads` extruded around `mesh` (vertices stay where the
/// artist put them).
pub fn artist(mesh: &Mesh, quads: QuadMesh, options: &CageOptions) -> Result<Cage, CageError> {
    artist_from(mesh, quads, options, None)
}

/// [`artist`], repairing by the `samples` of `mesh` made already
/// ([`CoverSamples::new`]).
pub fn artist_with(
    mesh: &Mesh,
    quads: QuadMesh,
    options: &CageOptions,
    samples: &CoverSamples,
) -> Result<Cage, CageError> {
    artist_from(mesh, quads, options, Some(samples))
}

fn artist_from(
    mesh: &Mesh,
    quads: QuadMesh,
    options: &CageOptions,
    given: Option<&CoverSamples>,
) -> Result<Cage, CageError> {
    check_length("depth", options.depth)?;
    check_length("margin", options.margin)?;
    let (_, lo, hi) = measure(mesh)?;
    if quads.quads.is_empty() {
        return Err(CageError::NoSurface);
    }
    if quads.quads.len() > MAX_SLABS as usize {
        return Err(CageError::Count(
            quads.quads.len().min(u32::MAX as usize) as u32
        ));
    }
    let nv = quads.positions.len();
    for (qi, q) in quads.quads.iter().enumerate() {
        if let Some(&bad) = q.iter().find(|&&i| i as usize >= nv) {
            return Err(CageError::QuadIndex {
                quad: qi,
                index: bad,
                vertices: nv,
            });
        }
    }
    let bvh = Bvh::new(mesh);
    let normals = shell::column_directions(&quads, &vertex_normals(&quads), 2, 0.3);
    let diagonal = (hi - lo).length();
    let depth = options.depth.meters(diagonal);
    let margin = options.margin.meters(diagonal);
    // Limits up to 3 times the requested extents or 15 % of the diagonal,
    // whichever is more, for the coverage repair.
    let limits: Vec<(f64, f64)> = (0..quads.positions.len())
        .into_par_iter()
        .map(|v| {
            let p = quads.positions[v];
            (
                inner_limit(&bvh, p, normals[v], (3.0 * depth).max(0.15 * diagonal)),
                thickness_limit(&bvh, p, normals[v], (3.0 * margin).max(0.15 * diagonal)),
            )
        })
        .collect();
    let inner = limits.iter().map(|l| l.0.min(depth)).collect();
    let outer = limits.iter().map(|l| l.1.min(margin)).collect();
    let samples = CoverSamples::given_or_made(given, mesh, &bvh, diagonal);
    Ok(warn_removed(extrude(
        quads,
        normals,
        (inner, outer, limits),
        None,
        None,
        &samples,
        options,
    )))
}

/// Area-weighted vertex normals of a quad mesh.
fn vertex_normals(q: &QuadMesh) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; q.positions.len()];
    for quad in &q.quads {
        let qn = shell::quad_normal(&quad.map(|i| q.positions[i as usize]));
        for &i in quad {
            n[i as usize] += qn;
        }
    }
    n.iter().map(|v| v.normalize_or(DVec3::Z)).collect()
}

/// Thickness limit along `dir` from surface point p: the last step (of 24,
/// up to `reach`) at which the mesh's closest point stays within 1.2 t of p,
/// times 0.8.
fn thickness_limit(bvh: &Bvh, p: DVec3, dir: DVec3, reach: f64) -> f64 {
    let steps = 24;
    let mut ok = 0.0;
    for s in 1..=steps {
        let t = reach * s as f64 / steps as f64;
        let q = p + dir * t;
        match bvh.closest(q) {
            Some(h) if h.point.distance(p) <= 1.2 * t => ok = t,
            _ => break,
        }
    }
    (0.8 * ok).max(reach / (4.0 * steps as f64))
}

/// The thickness below surface point `p` along `-n`: the smaller of
/// [`thickness_limit`] and 0.45 of the distance to the next wall a ray meets
/// (the middle of a thin part, less a tenth, so slabs from its two sides
/// stay apart).
fn inner_limit(bvh: &Bvh, p: DVec3, n: DVec3, reach: f64) -> f64 {
    let march = thickness_limit(bvh, p, -n, reach);
    let wall = bvh
        .closest_hit(p, -n, 1e-6 * reach, 2.0 * reach)
        .map_or(f64::INFINITY, |h| 0.45 * h.t);
    march.min(wall).max(reach / 96.0)
}

/// Extrudes `surface` along `normals` by the given (inner, outer) extents
/// per vertex, then alternates coverage and repair rounds within the
/// (inner, outer) limits.
fn extrude(
    surface: QuadMesh,
    normals: Vec<DVec3>,
    (inner, outer, limits): (Vec<f64>, Vec<f64>, Vec<(f64, f64)>),
    core: Option<&[(f64, f64)]>,
    tighten: Option<Tighten>,
    samples: &CoverSamples,
    options: &CageOptions,
) -> Cage {
    let mut cage = Cage {
        inner,
        outer,
        surface,
        normals,
        repair_rounds: 0,
        shell_level: None,
        removed: Vec::new(),
        relax_columns: 0,
        covered: 0.0,
    };
    // Repair on a coarser lattice (fast), check raises and the final cage
    // on the lattice the measures use (FINAL_CHECK³).
    let n = options.check_resolution.max(2);
    cage.repair_rounds = repair::make_valid(&mut cage, n, core, 20).0;
    // Raises driven by four samples per triangle, then (where large
    // triangles are sampled finer) by the measure's samples.
    let check = FINAL_CHECK.max(n);
    let drivers = [(&samples.repair, COVERAGE_ROUNDS)]
        .into_iter()
        .chain(samples.finer.iter().map(|f| (f, FINER_COVERAGE_ROUNDS)));
    for (driver, rounds) in drivers {
        let mut open: Vec<usize> = (0..driver.len()).collect();
        for _ in 0..rounds {
            if !repair::raise_for_coverage(&mut cage, driver, &mut open, &limits, check) {
                break;
            }
        }
    }
    let samples = samples.measure();
    if let Some(t) = tighten {
        repair::tighten(&mut cage, samples, t.crossing, t.margin, t.raise, check);
    }
    let (rounds, mut left) = repair::make_valid(&mut cage, FINAL_CHECK.max(n), core, 0);
    cage.repair_rounds += rounds;
    // What the repair left inverted, overlapping or shrunk to no thickness
    // is taken out: it covers nothing, and a simulation cannot step on it.
    let slabs = cage.slabs();
    left.extend((0..slabs.len()).filter(|&s| repair::degenerate(&slabs[s])));
    left.sort_unstable();
    left.dedup();
    repair::remove_slabs(&mut cage, &left);
    cage.covered = covered_area(&cage, samples);
    cage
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

/// The surface samples a cage must cover ([`index::exposed_samples`]),
/// made once per mesh: the automatic cage's tries ([`covering`]) and the
/// pipeline's measure of the cage kept share them, so that the winding
/// numbers behind them, a sizeable share of a run, are computed once (the
/// tuning record: docs/cage.md, section "Surface samples made once").
#[derive(Clone, Debug)]
pub struct CoverSamples {
    /// Four per triangle: what the coverage raises are driven by first.
    repair: Vec<(DVec3, f64)>,
    /// As `stoneweather slabs` measures coverage ([`index::SAMPLE_AREA`]:
    /// large triangles sampled finer, the same four on the others), where
    /// that differs from `repair` (`None`: no triangle is that large).
    finer: Option<Vec<(DVec3, f64)>>,
    /// The measure's shares of the whole area buried in the solid and
    /// facing sealed pockets ([`index::Exposed`]).
    buried: f64,
    sealed: f64,
}

impl CoverSamples {
    /// The samples of `mesh` (its exposed samples at four per triangle and
    /// at [`index::SAMPLE_AREA`], the winding numbers a distance of 1e-4
    /// of the bounding-box diagonal off each side).
    pub fn new(mesh: &Mesh) -> CoverSamples {
        let diagonal = mesh.bounds().map_or(0.0, |(lo, hi)| (hi - lo).length());
        Self::with(mesh, &Bvh::new(mesh), diagonal)
    }

    /// `given`, or, where none were, the samples of `mesh` made on its `bvh`.
    fn given_or_made<'a>(
        given: Option<&'a CoverSamples>,
        mesh: &Mesh,
        bvh: &Bvh,
        diagonal: f64,
    ) -> std::borrow::Cow<'a, CoverSamples> {
        match given {
            Some(s) => std::borrow::Cow::Borrowed(s),
            None => std::borrow::Cow::Owned(Self::with(mesh, bvh, diagonal)),
        }
    }

    /// [`CoverSamples::new`] on the mesh's `bvh`. Two sets, because the
    /// raises go by four samples per triangle first and by the finer ones
    /// after ([`FINER_COVERAGE_ROUNDS`]): driving every raise by the finer
    /// samples gives worse cages, even by the finer measure, and takes about
    /// twice as long, while the finer rounds after the coarse ones gain on
    /// meshes with large triangles for a fraction more time. A mesh whose
    /// triangles are all small (the OBJ bunny) has the same samples in both
    /// (the tuning record: docs/cage.md, section "Raises towards the finer
    /// samples").
    fn with(mesh: &Mesh, bvh: &Bvh, diagonal: f64) -> CoverSamples {
        let tris: Vec<[DVec3; 3]> = (0..mesh.triangles.len())
            .map(|t| mesh.triangles[t].map(|i| mesh.positions[i as usize]))
            .collect();
        let winding = WindingNumber::new(bvh);
        let eps = 1e-4 * diagonal;
        // No triangle is sampled finer: both are the same.
        if index::samples_at(&tris, index::SAMPLE_AREA).0.len() == 4 * tris.len() {
            let e = index::exposed_samples(&tris, bvh, &winding, eps, f64::INFINITY);
            return CoverSamples {
                repair: e.samples,
                finer: None,
                buried: e.buried,
                sealed: e.sealed,
            };
        }
        let mut sets = index::exposed_samples_at(
            &tris,
            bvh,
            &winding,
            eps,
            &[f64::INFINITY, index::SAMPLE_AREA],
        )
        .into_iter();
        let repair = sets.next().map(|e| e.samples).unwrap_or_default();
        let finer = sets.next().unwrap_or(index::Exposed {
            samples: Vec::new(),
            buried: 0.0,
            sealed: 0.0,
        });
        CoverSamples {
            repair,
            finer: Some(finer.samples),
            buried: finer.buried,
            sealed: finer.sealed,
        }
    }

    /// The samples the last raises, the tightening and the choice between
    /// candidate cages go by, and `stoneweather slabs` measures coverage
    /// on: the finer ones.
    pub fn measure(&self) -> &[(DVec3, f64)] {
        self.finer.as_deref().unwrap_or(&self.repair)
    }

    /// The share of the whole area buried in the solid (not to be covered).
    pub fn buried(&self) -> f64 {
        self.buried
    }

    /// The share of the whole area facing sealed pockets of air.
    pub fn sealed(&self) -> f64 {
        self.sealed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_and_targets_are_checked() {
        assert_eq!(Length::Fraction(0.5).meters(4.0), 2.0);
        assert!(check_length("depth", Length::Meters(-1.0)).is_err());
        assert!(check_length("depth", Length::Fraction(f64::NAN)).is_err());
    }

    #[test]
    fn an_artists_folded_quad_is_left_out() {
        // A unit cube, and an artist's cage of its six faces with one
        // folded into a bow tie: that slab is inverted at any extents.
        let tris = nets::tests_support::box_tris(DVec3::ZERO, DVec3::ONE);
        let positions: Vec<DVec3> = tris.iter().flatten().copied().collect();
        let triangles = (0..tris.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        let mesh = Mesh::from_triangles(positions, triangles);
        let corner =
            |i: u32| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        for flip in [false, true] {
            let mut quads: Vec<[u32; 4]> = nets::tests_support::BOX_FACES
                .iter()
                .map(|f| f.map(|i| i as u32))
                .collect();
            if flip {
                quads[0] = [0, 2, 1, 3];
            }
            let cage = QuadMesh {
                positions: (0..8).map(corner).collect(),
                quads,
            };
            let cage = artist(&mesh, cage, &CageOptions::default()).unwrap();
            let slabs = cage.slabs();
            let want = if flip { 5 } else { 6 };
            assert_eq!((slabs.len(), cage.removed.len()), (want, 6 - want));
            assert_eq!(cage.surface.positions.len(), 8);
            for s in &slabs {
                assert!(repair::halves(s).0 > repair::MIN_SCALED_JACOBIAN);
                assert!(!repair::degenerate(s));
            }
        }
    }

    #[test]
    fn thickness_limit_stops_at_the_middle_of_a_plate() {
        // Plate 0.1 thick (z in [0, 0.1]), wide.
        let tris =
            nets::tests_support::box_tris(DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.1));
        let bvh = Bvh::new(&tris[..]);
        let d = thickness_limit(&bvh, DVec3::new(0.0, 0.0, 0.1), -DVec3::Z, 0.3);
        assert!(d > 0.025 && d <= 0.05, "{d}");
        // Nothing in the way: the full reach, times 0.8.
        let d = thickness_limit(&bvh, DVec3::new(0.0, 0.0, 0.1), DVec3::Z, 0.3);
        assert!((d - 0.24).abs() < 1e-9, "{d}");
    }
}
