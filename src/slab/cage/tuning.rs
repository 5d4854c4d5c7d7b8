//! The automatic cage's tuning constants: shell levels, relaxation rounds,
//! repair rounds and the lattices the cage is checked on (why each value:
//! its doc; the measurements behind them: docs/cage.md).

/// Rounds of relaxation [`Relaxation::Auto`](super::Relaxation::Auto) tries on each shell, in this
/// order (a tie keeps the earlier). Which count covers the most depends on
/// the mesh, and each of these is the one kept on some shared mesh at the
/// default 300 slabs. Coverage against the rounds is not smooth, so more
/// counts would mostly pick the luckiest, each for one more build per
/// shell; 15 and 30 rounds, tried as well, beat these three on one mesh
/// only (fandisk), which 20 rounds cover entirely (the tuning record, with
/// the coverage of every candidate: docs/cage.md, section "Rounds of
/// relaxation tried").
pub const AUTO_ROUNDS: [u32; 3] = [0, 10, 20];

/// Lower shell levels, in net cells, on which [`automatic`](super::automatic()) also builds a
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

/// Lower shell levels, in net cells, on which [`automatic`](super::automatic()) also builds a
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

/// The fraction of the surface facing air a cage may leave outside its
/// slabs before the pipelines warn (the slab issue's goal: coverage 1 to
/// 1e-4).
pub const COVERAGE_GOAL: f64 = 1e-4;

/// Lattice n³ on which the finished cage is checked for inversion and
/// overlaps (as `stoneweather slabs` measures it).
pub const FINAL_CHECK: u32 = 8;

/// Most rounds of raising extents towards uncovered surface samples.
pub const COVERAGE_ROUNDS: u32 = 24;

/// Most rounds of raising extents towards the measure's samples that lie
/// outside every slab, after the [`COVERAGE_ROUNDS`] driven by four samples
/// per triangle, where large triangles are sampled finer (`CoverSamples`).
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
/// ([`shell::column_directions`](super::shell::column_directions)), starting from the shell's vertex
/// normals. Too few rounds and neighbouring columns follow every turn of
/// their start directions, so they cross soon below the surface, where
/// deepening a slab past a sample inverts it or a neighbour; too many and
/// the slabs lean, leaving gaps beside them. Three rounds cover the most,
/// or nearly so, on every shared mesh (the tuning record: docs/cage.md,
/// section "Column smoothing").
pub const COLUMN_SMOOTHING: u32 = 3;
