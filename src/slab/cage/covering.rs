//! A slab count chosen by coverage: the automatic cage built again with
//! twice the slabs until it covers the asked-for fraction of the surface.
//!
//! Why: at a fixed count the automatic cage leaves parts finer than its
//! slabs outside them (the bunny's ears at the default 300 slabs), and
//! which count covers a mesh cannot be told before its cage is built. A
//! batch user who needs the whole surface to weather asks for the fraction
//! instead (`stoneweather slabs --coverage 0.9999`; the tuning record:
//! docs/cage.md, section "Coverage-driven slab count").
//!
//! The tries: the requested target first, then each with twice the slabs
//! ([`Target::Count`] doubled, [`Target::Size`] divided by √2), or four
//! times while the shortfall is over ten times what the goal allows
//! (`steps_towards`; twice where four times would pass `max_slabs`), while
//! the next count stays within `max_slabs` (a try the mesh cannot make,
//! over [`super::MAX_SLABS`] slabs, ends them too). The first cage whose
//! [`Cage::covered`] reaches the goal is kept; if none does, the one that
//! covers the most (the earlier, fewer slabs, on a tie). Deterministic: each
//! try is [`super::automatic()`], itself deterministic.

use super::{automatic_with, Cage, CageError, CageOptions, CoverSamples, Target};
use crate::mesh::Mesh;

/// The most slabs a try may have unless the caller says otherwise
/// (`stoneweather slabs --max-slabs`; `weather --coverage` always): 20,000,
/// twice the finest cage the tests build.
pub const DEFAULT_MAX_SLABS: u32 = 20_000;

/// One cage built on the way to the goal.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Try {
    /// Slabs in the cage built.
    pub slabs: usize,
    /// Its [`Cage::covered`].
    pub surface_coverage: f64,
}

/// The automatic cage of `mesh` with the fewest doublings of the slab count
/// (as `steps_towards` takes them) that cover at least `goal` of its
/// surface facing air (0 < goal ≤ 1), no try over `max_slabs` slabs; with
/// every try made, in order.
pub fn covering(
    mesh: &Mesh,
    options: &CageOptions,
    goal: f64,
    max_slabs: u32,
) -> Result<(Cage, Vec<Try>), CageError> {
    check_goal(goal)?;
    covering_with(mesh, options, goal, max_slabs, &CoverSamples::new(mesh))
}

/// A coverage goal is a fraction of the surface: 0 < goal ≤ 1 (NaN fails).
pub fn check_goal(goal: f64) -> Result<(), CageError> {
    if goal > 0.0 && goal <= 1.0 {
        Ok(())
    } else {
        Err(CageError::Goal(goal))
    }
}

/// [`covering`] on the `samples` of `mesh` made already
/// ([`CoverSamples::new`]): every try is measured on them, since they
/// depend on the mesh alone.
pub fn covering_with(
    mesh: &Mesh,
    options: &CageOptions,
    goal: f64,
    max_slabs: u32,
    samples: &CoverSamples,
) -> Result<(Cage, Vec<Try>), CageError> {
    check_goal(goal)?;
    let tried = |c: &Cage| Try {
        slabs: c.surface.quads.len(),
        surface_coverage: c.covered,
    };
    let mut opts = *options;
    let mut best = automatic_with(mesh, &opts, samples)?;
    let mut tries = vec![tried(&best)];
    while best.covered < goal {
        // The next count, from the slabs built and the slabs asked for
        // (a net comes within 10 % of its target, so either may be higher).
        let last = tries[tries.len() - 1].slabs as u64;
        let asked = match opts.target {
            Target::Count(n) => n as u64,
            Target::Size(_) => 0,
        };
        let Some(steps) = (1..=steps_towards(best.covered, goal))
            .rev()
            .find(|&k| (last.max(asked) << k) <= max_slabs as u64)
        else {
            break;
        };
        for _ in 0..steps {
            opts.target = doubled(opts.target);
        }
        let cage = match automatic_with(mesh, &opts, samples) {
            Ok(cage) => cage,
            // A try the mesh cannot make (over MAX_SLABS) ends the tries:
            // the cages built so far stand, as when `max_slabs` ends them.
            Err(CageError::TooFine { .. }) => break,
            Err(e) => return Err(e),
        };
        tracing::info!(
            "{} slabs cover {:.6} (goal {})",
            cage.surface.quads.len(),
            cage.covered,
            crate::num::Num(goal)
        );
        tries.push(tried(&cage));
        let reached = cage.covered >= goal;
        if cage.covered > best.covered {
            best = cage;
        }
        if reached {
            break;
        }
    }
    Ok((best, tries))
}

/// Doublings of the slab count for the next try: two (four times the slabs)
/// while more than ten times the area the goal allows is uncovered, else
/// one. Each try costs about the same whatever its count (a coarse cage
/// builds nine candidates), so fewer tries save more than a tight count
/// (the tuning record: docs/cage.md, section "Coverage-driven slab count").
fn steps_towards(covered: f64, goal: f64) -> u32 {
    if 1.0 - covered > 10.0 * (1.0 - goal) {
        2
    } else {
        1
    }
}

/// The target with about twice the slabs.
fn doubled(target: Target) -> Target {
    match target {
        Target::Count(n) => Target::Count(n.saturating_mul(2)),
        Target::Size(s) => Target::Size(s / std::f64::consts::SQRT_2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use glam::DVec3;

    /// A closed box, 1 × 1 × 0.1 m (a plate): 12 triangles.
    fn plate() -> Mesh {
        super::super::nets::tests_support::box_mesh(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.1))
    }

    #[test]
    fn doubling_doubles_the_count_and_shrinks_the_size_by_root_two() {
        assert_eq!(doubled(Target::Count(300)), Target::Count(600));
        let Target::Size(s) = doubled(Target::Size(2.0)) else {
            panic!("a size stays a size");
        };
        assert!((s * s - 2.0).abs() < 1e-12);
    }

    #[test]
    fn four_times_the_slabs_while_far_from_the_goal() {
        assert_eq!(steps_towards(0.99, 0.9999), 2);
        assert_eq!(steps_towards(0.9985, 0.9999), 2);
        assert_eq!(steps_towards(0.9995, 0.9999), 1);
        assert_eq!(steps_towards(0.5, 1.0), 2);
    }

    #[test]
    fn a_goal_outside_zero_to_one_is_refused() {
        let m = plate();
        for goal in [0.0, -0.5, 1.5, f64::NAN] {
            let r = covering(&m, &CageOptions::default(), goal, 1000);
            assert!(matches!(r, Err(CageError::Goal(_))), "{goal}");
        }
    }

    /// A goal the first cage cannot reach with a cap that allows no second
    /// try: one try, and the cage is the first.
    #[test]
    fn the_cap_stops_the_tries() {
        let m = plate();
        let opts = CageOptions {
            target: Target::Count(40),
            ..Default::default()
        };
        let (cage, tries) = covering(&m, &opts, 1.0, 40).unwrap();
        assert!(
            tries[0].surface_coverage < 1.0,
            "{tries:?}: the goal was reached"
        );
        assert_eq!(tries.len(), 1);
        assert_eq!(tries[0].slabs, cage.surface.quads.len());
        assert_eq!(tries[0].surface_coverage, cage.covered);
    }

    /// The kept cage is the first that reaches the goal, or the best try;
    /// the counts grow try by try.
    #[test]
    fn tries_grow_and_the_kept_cage_is_the_first_to_reach_the_goal_or_the_best() {
        let m = plate();
        let opts = CageOptions {
            target: Target::Count(20),
            ..Default::default()
        };
        let (cage, tries) = covering(&m, &opts, 1.0, 400).unwrap();
        // The plate's convex edges leave 2 % uncovered at 16 slabs: the
        // loop is exercised (measured: 16, 86, 330 slabs, 1.0 at 330; by
        // doubling alone 16, 46, 86, 154).
        assert!(tries.len() > 1, "{tries:?}");
        for w in tries.windows(2) {
            assert!(w[1].slabs > w[0].slabs, "{tries:?}");
            assert!(
                w[0].surface_coverage < 1.0,
                "went on past the goal: {tries:?}"
            );
        }
        let reached = tries.iter().find(|t| t.surface_coverage >= 1.0);
        let want = match reached {
            Some(t) => t.surface_coverage,
            None => tries.iter().map(|t| t.surface_coverage).fold(0.0, f64::max),
        };
        assert_eq!(cage.covered, want);
        if let Some(t) = reached {
            assert_eq!(cage.surface.quads.len(), t.slabs);
        }
    }
}
