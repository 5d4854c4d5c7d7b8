//! The options of a cage: its slab count or size, depth and margin, and
//! how the automatic cage's inner ends are relaxed.

/// A length in meters or as a fraction of the mesh's bounding-box diagonal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    Meters(f64),
    Fraction(f64),
}

/// Slabs the automatic cage aims for when no count or size is given.
pub const DEFAULT_SLABS: u32 = 300;
/// Inner depth of the slabs below the surface: 3 % of the diagonal.
pub const DEFAULT_DEPTH: Length = Length::Fraction(0.03);
/// Outer margin of the slabs above the surface: 1.5 % of the diagonal.
pub const DEFAULT_MARGIN: Length = Length::Fraction(0.015);

/// As the command line writes it: meters (`0.01`), or a percentage of the
/// diagonal (`3%`).
impl std::fmt::Display for Length {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Length::Meters(m) => write!(f, "{m}"),
            Length::Fraction(x) => write!(f, "{}%", x * 100.0),
        }
    }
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

/// As the command line gives it, for messages: `--slabs N` or
/// `--slab-size S m`.
impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Target::Count(n) => write!(f, "--slabs {n}"),
            Target::Size(s) => write!(f, "--slab-size {} m", crate::num::Num(*s)),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CageOptions {
    pub target: Target,
    /// Inner depth below the surface (default 3 % of the diagonal).
    pub depth: Length,
    /// Outer margin above the surface (default 1.5 % of the diagonal).
    pub margin: Length,
    /// Lattice n³ on which overlaps are checked while repairing (default 6;
    /// inversion is checked at the points of [`super::repair::halves`], and the
    /// finished cage on [`super::FINAL_CHECK`]³).
    pub check_resolution: u32,
    /// Relaxation of the automatic cage's inner ends (`super::inner::relax`;
    /// default [`Relaxation::Auto`]).
    pub inner_relaxation: Relaxation,
}

/// How the automatic cage's inner column ends are relaxed (`super::inner::relax`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Relaxation {
    /// Where the shells stand above the margin (about 300 slabs: 0.75, 0.6
    /// and 0.5 cell), the cage is built on each with each count of
    /// [`super::AUTO_ROUNDS`] (0, unrelaxed, first), and the one that covers the
    /// most of the measure's samples (`super::CoverSamples`) is kept (a tie keeps the earlier). A
    /// fine cage, built on up to four shells, is not relaxed: there
    /// relaxation loses.
    Auto,
    /// Exactly this many rounds on every shell (0: none).
    Rounds(u32),
}

impl Default for CageOptions {
    fn default() -> Self {
        CageOptions {
            target: Target::Count(DEFAULT_SLABS),
            depth: DEFAULT_DEPTH,
            margin: DEFAULT_MARGIN,
            check_resolution: 6,
            inner_relaxation: Relaxation::Auto,
        }
    }
}
