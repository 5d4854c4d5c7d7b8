//! The automatic cage: surface nets of an offset of the signed distance,
//! sized to the target, on one or more shell levels, with their columns
//! (steps 1 to 3 of the cage module's doc) extruded and repaired by
//! [`super::extrude`].

use super::extrude::{extrude, inner_limit, Tighten};
use super::{
    artist_cage::vertex_normals, check_options, inner, measure, nets, shell, warn_removed, Cage,
    CageError, CageOptions, CoverSamples, QuadMesh, Relaxation, Target, AUTO_LEVELS_PER_CELL,
    AUTO_ROUNDS, COLUMN_SMOOTHING, FINE_LEVELS_PER_CELL, LEVEL_PER_CELL, MAX_SLABS,
};
use crate::mesh::{Bvh, Mesh, WindingNumber};
use glam::DVec3;
use rayon::prelude::*;

/// The automatic cage of `mesh`.
pub fn automatic(mesh: &Mesh, options: &CageOptions) -> Result<Cage, CageError> {
    automatic_from(mesh, options, None)
}

/// [`automatic`], choosing between candidates by the `samples` of `mesh`
/// made already (`CoverSamples::new`).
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
    check_options(mesh, options)?;
    let (area, lo, hi) = measure(mesh)?;
    let diagonal = (hi - lo).length();
    let margin = options.margin.meters(diagonal);
    let bvh = Bvh::new(mesh);
    let winding = WindingNumber::new(&bvh);
    // The shell's level: the margin, but at least `per_cell` cells, so that
    // parts thinner than a cell (the bunny's ears) fatten into the net
    // instead of falling between its grid nodes.
    let level_for = |cell: f64, per_cell: f64| margin.max(per_cell * cell);
    // Too fine, either way, for the target asked for: the message names it.
    let too_fine = || CageError::TooFine {
        target: options.target,
    };
    let net_at = |cell: f64, level: f64| {
        nets::surface_net(&bvh, &winding, lo, hi, cell, level).ok_or_else(too_fine)
    };
    let checked = |net: QuadMesh| {
        if net.quads.is_empty() {
            return Err(CageError::NoSurface);
        }
        if net.quads.len() > MAX_SLABS as usize {
            return Err(too_fine());
        }
        Ok(net)
    };
    // The net sized to the target, on the level `per_cell` cells up.
    let fit = |per_cell: f64| -> Result<(QuadMesh, f64), CageError> {
        let (net, cell) = match options.target {
            Target::Count(n) => {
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
            Target::Size(s) => (net_at(s, level_for(s, per_cell))?, s),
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
    let build = Build {
        bvh: &bvh,
        winding: &winding,
        margin,
        depth,
        diagonal,
        samples: &samples,
        options,
        rounds,
    };
    let shell_of = |net: QuadMesh, level: f64| build.cage_on(net, level);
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

/// What every shell's cage is built with.
struct Build<'a> {
    bvh: &'a Bvh,
    winding: &'a WindingNumber<'a>,
    /// The outer margin asked for, meters.
    margin: f64,
    /// The inner depth asked for, meters.
    depth: f64,
    /// The mesh's bounding-box diagonal, meters.
    diagonal: f64,
    samples: &'a CoverSamples,
    options: &'a CageOptions,
    /// The counts of relaxation rounds to try.
    rounds: &'a [u32],
}

impl Build<'_> {
    /// The cage on `net` with its shell at `level` above the surface (steps 2
    /// to 6 of the module's doc); with more than one count
    /// of relaxation rounds, a cage is built for each
    /// and the one that covers the most of the samples is kept (the first of
    /// equals). Returns it with the share of the samples it covers
    /// ([`Cage::covered`]).
    fn cage_on(&self, net: QuadMesh, level: f64) -> Cage {
        let Build {
            bvh,
            winding,
            margin,
            depth,
            diagonal,
            samples,
            options,
            rounds,
        } = *self;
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

/// The cell size a net was made at: its median edge length (a net's edges
/// run about one cell).
fn net_cell(net: &QuadMesh) -> f64 {
    let e: Vec<f64> = net
        .quads
        .iter()
        .flat_map(|q| (0..4).map(move |k| (q[k], q[(k + 1) % 4])))
        .map(|(a, b)| net.positions[a as usize].distance(net.positions[b as usize]))
        .collect();
    crate::slab::median(e)
}
