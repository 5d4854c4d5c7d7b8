//! The outer shell of the automatic cage: a surface net of the level set
//! φ = m of the signed distance (m the outer margin), its vertices moved onto
//! that level set and relaxed along it, and the columns that run from each
//! shell vertex down through the surface.
//!
//! Why the offset surface and not the surface itself: the level set φ = m is
//! smoother than the mesh (convex creases become cylinders of radius m, thin
//! parts are fattened by 2m, gaps under 2m close), so a net at slab size
//! follows it without folds, and every point of the mesh lies within m of it.
//! [`shell`] also returns the distance gradient at each vertex (the
//! direction to the closest point of the mesh). The cage's columns do not
//! start from it but from the shell's own vertex normals, smoothed over the
//! one-ring ([`column_directions`]): under a shell that bridges a valley or
//! a hole, the gradient points at the lips, where columns along it would
//! converge, while the shell's normals point down into it (the tuning
//! record: docs/cage.md, section "Columns along the shell's normals").

use super::nets::QuadMesh;
use crate::mesh::{Bvh, WindingNumber};
use glam::DVec3;
use rayon::prelude::*;

/// A point moved onto the level set φ = `level`, and the outward unit
/// direction of the distance gradient there (from its closest point on the
/// mesh).
pub fn snap(bvh: &Bvh, winding: &WindingNumber, x: DVec3, level: f64) -> (DVec3, DVec3) {
    let mut x = x;
    let mut dir = DVec3::ZERO;
    for _ in 0..3 {
        let Some(h) = bvh.closest(x) else {
            return (x, DVec3::Z);
        };
        let v = x - h.point;
        let len = v.length();
        if len <= 1e-12 * level.max(1e-300) {
            // On the surface: the face normal, signed by the winding number.
            let k = bvh.ids.iter().position(|&i| i == h.triangle).unwrap_or(0);
            let t = bvh.triangles[k];
            let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or(DVec3::Z);
            let n = if winding.inside(h.point + n * 1e-3 * level) {
                -n
            } else {
                n
            };
            dir = n;
            x = h.point + n * level;
            continue;
        }
        // Outward: away from the surface if x is outside, towards it if in.
        let out = if winding.inside(x) { -v / len } else { v / len };
        dir = out;
        let next = h.point + out * level;
        let moved = next.distance(x);
        x = next;
        if moved <= 1e-9 * level {
            break;
        }
    }
    (x, dir)
}

/// Vertex one-rings of a quad mesh (sorted, without repeats).
pub fn rings(q: &QuadMesh) -> Vec<Vec<u32>> {
    let mut r = vec![Vec::new(); q.positions.len()];
    for quad in &q.quads {
        for e in 0..4 {
            let (a, b) = (quad[e], quad[(e + 1) % 4]);
            r[a as usize].push(b);
            r[b as usize].push(a);
        }
    }
    for l in &mut r {
        l.sort_unstable();
        l.dedup();
    }
    r
}

/// The quads around each vertex of `q`, in quad order.
pub fn quads_of_vertices(q: &QuadMesh) -> Vec<Vec<u32>> {
    let mut of_vertex = vec![Vec::new(); q.positions.len()];
    for (qi, quad) in q.quads.iter().enumerate() {
        for &i in quad {
            of_vertex[i as usize].push(qi as u32);
        }
    }
    of_vertex
}

pub fn quad_normal(p: &[DVec3; 4]) -> DVec3 {
    0.5 * (p[2] - p[0]).cross(p[3] - p[1])
}

/// The smallest cosine between a corner normal of the quad and `dir`s at
/// its corners (1 for a flat square facing the directions, ≤ 0 where the
/// quad folds over or turns away from them).
pub fn worst_corner(p: &[DVec3; 4], dirs: &[DVec3; 4]) -> f64 {
    (0..4)
        .map(|c| {
            let nc = (p[(c + 1) % 4] - p[c])
                .cross(p[(c + 3) % 4] - p[c])
                .normalize_or_zero();
            nc.dot(dirs[c])
        })
        .fold(f64::INFINITY, f64::min)
}

/// The net snapped onto φ = `level`, with `rounds` of tangential relaxation
/// (each vertex halfway to its one-ring's centroid, then snapped again; a
/// move that makes a quad worse than cosine 0.3 against the gradient is
/// undone). Returns the shell and the gradient directions at its vertices.
pub fn shell(
    bvh: &Bvh,
    winding: &WindingNumber,
    net: QuadMesh,
    level: f64,
    rounds: u32,
) -> (QuadMesh, Vec<DVec3>) {
    let snapped: Vec<(DVec3, DVec3)> = net
        .positions
        .par_iter()
        .map(|&p| snap(bvh, winding, p, level))
        .collect();
    let mut pos: Vec<DVec3> = snapped.iter().map(|s| s.0).collect();
    let mut dir: Vec<DVec3> = snapped.iter().map(|s| s.1).collect();
    // Quads whose snapped corners fold go back to the net, halfway at a time.
    let quality = |pos: &[DVec3], dir: &[DVec3], q: &[u32; 4]| {
        worst_corner(&q.map(|i| pos[i as usize]), &q.map(|i| dir[i as usize]))
    };
    for round in 0..4 {
        let mut back = vec![false; pos.len()];
        for q in &net.quads {
            if quality(&pos, &dir, q) <= 0.2 {
                for &i in q {
                    back[i as usize] = true;
                }
            }
        }
        if !back.contains(&true) {
            break;
        }
        for (v, &b) in back.iter().enumerate() {
            if b {
                pos[v] = if round < 3 {
                    (pos[v] + net.positions[v]) * 0.5
                } else {
                    net.positions[v]
                };
            }
        }
    }
    let ring = rings(&net);
    let of_vertex = quads_of_vertices(&net);
    for _ in 0..rounds {
        let moved: Vec<(DVec3, DVec3)> = (0..pos.len())
            .into_par_iter()
            .map(|v| {
                if ring[v].is_empty() {
                    return (pos[v], dir[v]);
                }
                let c: DVec3 =
                    ring[v].iter().map(|&j| pos[j as usize]).sum::<DVec3>() / ring[v].len() as f64;
                snap(bvh, winding, (pos[v] + c) * 0.5, level)
            })
            .collect();
        // Accept a vertex's move only if none of its quads gets bad.
        for v in 0..pos.len() {
            let (old_p, old_d) = (pos[v], dir[v]);
            let before = of_vertex[v]
                .iter()
                .map(|&q| quality(&pos, &dir, &net.quads[q as usize]))
                .fold(f64::INFINITY, f64::min);
            pos[v] = moved[v].0;
            dir[v] = moved[v].1;
            let after = of_vertex[v]
                .iter()
                .map(|&q| quality(&pos, &dir, &net.quads[q as usize]))
                .fold(f64::INFINITY, f64::min);
            if after < 0.3 && after < before {
                pos[v] = old_p;
                dir[v] = old_d;
            }
        }
    }
    (
        QuadMesh {
            positions: pos,
            quads: net.quads,
        },
        dir,
    )
}

/// Column directions: the unit directions `start` (the automatic cage
/// passes the shell's vertex normals, an artist's cage its quads') averaged
/// over the one-ring (`rounds` times, the vertex's own weighted 2), then
/// turned towards every adjacent quad of the shell until the cosine with
/// each is at least `min_cos`.
pub fn column_directions(
    shell: &QuadMesh,
    start: &[DVec3],
    rounds: u32,
    min_cos: f64,
) -> Vec<DVec3> {
    let ring = rings(shell);
    let mut n: Vec<DVec3> = start.to_vec();
    for _ in 0..rounds {
        let old = n.clone();
        for (v, nv) in n.iter_mut().enumerate() {
            let s: DVec3 = ring[v].iter().map(|&j| old[j as usize]).sum();
            *nv = (old[v] * 2.0 + s).normalize_or(old[v]);
        }
    }
    turn_towards_quads(shell, &mut n, min_cos);
    n
}

/// Per vertex, the unit normals of the quads around it (zero for a
/// collapsed quad), in quad order.
pub fn quad_normals_around(q: &QuadMesh) -> Vec<Vec<DVec3>> {
    let mut around: Vec<Vec<DVec3>> = vec![Vec::new(); q.positions.len()];
    for quad in &q.quads {
        let n = quad_normal(&quad.map(|i| q.positions[i as usize])).normalize_or_zero();
        for &i in quad {
            around[i as usize].push(n);
        }
    }
    around
}

/// Turns each direction towards the unit normals of its quads until it
/// makes a cosine of at least `min_cos` with every one: a slab's Jacobian
/// changes sign with the dot product of its column and its quad's normal.
pub fn turn_towards_quads(q: &QuadMesh, normals: &mut [DVec3], min_cos: f64) {
    for (n, qs) in normals.iter_mut().zip(&quad_normals_around(q)) {
        for _ in 0..16 {
            let Some(worst) = qs
                .iter()
                .copied()
                .min_by(|a, b| a.dot(*n).total_cmp(&b.dot(*n)))
            else {
                break;
            };
            if worst.dot(*n) >= min_cos {
                break;
            }
            *n = (*n + worst * 0.5).normalize_or(worst);
        }
    }
}

/// How many quads use each edge (a, b), a < b.
fn edge_uses(quads: &[[u32; 4]]) -> std::collections::HashMap<(u32, u32), usize> {
    crate::mesh::edge_uses(quads).into_iter().collect()
}

/// Splits the vertices where the net pinches (its quads around a vertex form
/// more than one fan, joined through edges used by exactly two quads): each
/// fan after the first gets its own copy of the vertex, moved a fifth of the
/// way towards the centroid of its fan's quads, so that the shell is a
/// manifold and every slab has one well-defined column per corner.
pub fn split_pinches(net: QuadMesh) -> QuadMesh {
    let QuadMesh {
        mut positions,
        mut quads,
    } = net;
    let uses = edge_uses(&quads);
    let mut around: Vec<Vec<(u32, u8)>> = vec![Vec::new(); positions.len()];
    for (qi, q) in quads.iter().enumerate() {
        for (c, &v) in q.iter().enumerate() {
            around[v as usize].push((qi as u32, c as u8));
        }
    }
    let original = positions.len();
    for v in 0..original {
        let inc = &around[v];
        if inc.len() < 2 {
            continue;
        }
        // Fans by flood fill over shared manifold edges at v.
        let mut fan = vec![usize::MAX; inc.len()];
        let mut fans = 0;
        for start in 0..inc.len() {
            if fan[start] != usize::MAX {
                continue;
            }
            fan[start] = fans;
            let mut stack = vec![start];
            while let Some(a) = stack.pop() {
                let qa = quads[inc[a].0 as usize];
                let ca = inc[a].1 as usize;
                let na = [qa[(ca + 1) % 4], qa[(ca + 3) % 4]];
                for b in 0..inc.len() {
                    if fan[b] != usize::MAX {
                        continue;
                    }
                    let qb = quads[inc[b].0 as usize];
                    let cb = inc[b].1 as usize;
                    let nb = [qb[(cb + 1) % 4], qb[(cb + 3) % 4]];
                    let shared = na.iter().find(|w| nb.contains(w));
                    if let Some(&w) = shared {
                        let vv = v as u32;
                        if uses.get(&(vv.min(w), vv.max(w))) == Some(&2) {
                            fan[b] = fans;
                            stack.push(b);
                        }
                    }
                }
            }
            fans += 1;
        }
        for f in 1..fans {
            let copy = positions.len() as u32;
            let mut centroid = DVec3::ZERO;
            let mut count = 0.0;
            for (k, &(qi, c)) in inc.iter().enumerate() {
                if fan[k] == f {
                    let q = quads[qi as usize];
                    centroid += q.iter().map(|&i| positions[i as usize]).sum::<DVec3>() / 4.0;
                    count += 1.0;
                    quads[qi as usize][c as usize] = copy;
                }
            }
            let p = positions[v];
            positions.push(p + (centroid / count - p) * 0.2);
        }
    }
    QuadMesh { positions, quads }
}

/// Closes the holes of one quad in a net: a loop of four boundary edges
/// (edges of one quad only), each vertex on one boundary edge out and one
/// in, gets the quad that fills it, oriented like its neighbours. Splitting
/// the pinches where two sheets of the net touch along an edge can leave
/// such a hole; a slab missing there leaves the surface under it uncovered.
/// Returns the net and the quads added.
pub fn fill_quad_holes(net: QuadMesh) -> (QuadMesh, usize) {
    let QuadMesh {
        positions,
        mut quads,
    } = net;
    let uses = edge_uses(&quads);
    // The hole runs against its neighbours' boundary edges: a -> b in a
    // quad is b -> a in the hole.
    let mut succ: std::collections::BTreeMap<u32, Vec<u32>> = std::collections::BTreeMap::new();
    for q in &quads {
        for e in 0..4 {
            let (a, b) = (q[e], q[(e + 1) % 4]);
            if uses[&(a.min(b), a.max(b))] == 1 {
                succ.entry(b).or_default().push(a);
            }
        }
    }
    let one = |v: u32| match succ.get(&v).map(Vec::as_slice) {
        Some([w]) => Some(*w),
        _ => None,
    };
    let mut added = 0;
    let mut done = std::collections::BTreeSet::new();
    for &x0 in succ.keys() {
        if done.contains(&x0) {
            continue;
        }
        let Some(x1) = one(x0) else { continue };
        let Some(x2) = one(x1) else { continue };
        let Some(x3) = one(x2) else { continue };
        if one(x3) != Some(x0) || [x0, x1, x2].contains(&x3) || x0 == x2 || x1 == x3 {
            continue;
        }
        done.extend([x0, x1, x2, x3]);
        quads.push([x0, x1, x2, x3]);
        added += 1;
    }
    (QuadMesh { positions, quads }, added)
}

/// Moves the vertices of quads that do not face their columns (worst corner
/// cosine ≤ 0.3) towards their one-ring centroids (a quarter, half, three
/// quarters or all the way, each also snapped onto φ = `level`), keeping the
/// candidate that most raises the worst corner of the vertex's quads; up to
/// `rounds` rounds. Returns the quads still not facing their columns.
pub fn untangle(
    bvh: &Bvh,
    winding: &WindingNumber,
    shell: &mut QuadMesh,
    columns: &mut [DVec3],
    level: f64,
    rounds: u32,
) -> usize {
    let ring = rings(shell);
    let of_vertex = quads_of_vertices(shell);
    let quality = |pos: &[DVec3], cols: &[DVec3], q: &[u32; 4]| {
        worst_corner(&q.map(|i| pos[i as usize]), &q.map(|i| cols[i as usize]))
    };
    let worst_at = |pos: &[DVec3], cols: &[DVec3], v: usize| {
        of_vertex[v]
            .iter()
            .map(|&q| quality(pos, cols, &shell.quads[q as usize]))
            .fold(f64::INFINITY, f64::min)
    };
    let count_bad = |pos: &[DVec3], cols: &[DVec3]| {
        shell
            .quads
            .iter()
            .filter(|q| quality(pos, cols, q) <= 0.3)
            .count()
    };
    let mut pos = shell.positions.clone();
    for _ in 0..rounds {
        let mut verts: Vec<usize> = shell
            .quads
            .iter()
            .filter(|q| quality(&pos, columns, q) <= 0.3)
            .flat_map(|q| q.iter().map(|&i| i as usize))
            .collect();
        if verts.is_empty() {
            break;
        }
        verts.sort_unstable();
        verts.dedup();
        for v in verts {
            if ring[v].is_empty() {
                continue;
            }
            let c: DVec3 =
                ring[v].iter().map(|&j| pos[j as usize]).sum::<DVec3>() / ring[v].len() as f64;
            let start = pos[v];
            let mut best = (worst_at(&pos, columns, v), start);
            for t in [0.25, 0.5, 0.75, 1.0] {
                let p = start + (c - start) * t;
                for cand in [p, snap(bvh, winding, p, level).0] {
                    pos[v] = cand;
                    let q = worst_at(&pos, columns, v);
                    if q > best.0 {
                        best = (q, cand);
                    }
                }
            }
            pos[v] = best.1;
        }
        let probe = QuadMesh {
            positions: pos.clone(),
            quads: shell.quads.clone(),
        };
        turn_towards_quads(&probe, columns, 0.5);
    }
    let left = count_bad(&pos, columns);
    shell.positions = pos;
    left
}

#[cfg(test)]
mod tests {
    use super::super::nets::{surface_net, tests_support::box_tris};
    use super::*;

    #[test]
    fn a_one_quad_hole_is_filled_the_right_way_round() {
        let (lo, hi) = (DVec3::ZERO, DVec3::new(1.0, 0.6, 0.4));
        let tris = box_tris(lo, hi);
        let bvh = Bvh::new(&tris[..]);
        let wn = WindingNumber::new(&bvh);
        let net = surface_net(&bvh, &wn, lo, hi, 0.1, 0.05).unwrap();
        let (same, none) = fill_quad_holes(net.clone());
        assert_eq!((none, &same), (0, &net));
        let mut holed = net.clone();
        let gone = holed.quads.remove(17);
        let (filled, added) = fill_quad_holes(holed);
        assert_eq!(added, 1);
        let back = *filled.quads.last().unwrap();
        // The same quad, up to where its corners start.
        let turns: Vec<[u32; 4]> = (0..4)
            .map(|r| [0, 1, 2, 3].map(|k| gone[(k + r) % 4]))
            .collect();
        assert!(turns.contains(&back), "{back:?} vs {gone:?}");
    }

    #[test]
    fn snapped_shell_of_a_box_lies_at_the_margin() {
        let (lo, hi) = (DVec3::ZERO, DVec3::new(1.0, 0.6, 0.4));
        let tris = box_tris(lo, hi);
        let bvh = Bvh::new(&tris[..]);
        let wn = WindingNumber::new(&bvh);
        let m = 0.05;
        let net = surface_net(&bvh, &wn, lo, hi, 0.1, m).unwrap();
        let (shell, dir) = shell(&bvh, &wn, net, m, 3);
        for (p, d) in shell.positions.iter().zip(&dir) {
            let h = bvh.closest(*p).unwrap();
            assert!((h.distance - m).abs() < 1e-9, "{}", h.distance);
            assert!(((*p - h.point) / m - *d).length() < 1e-9);
        }
        for q in &shell.quads {
            let c = worst_corner(
                &q.map(|i| shell.positions[i as usize]),
                &q.map(|i| dir[i as usize]),
            );
            assert!(c > 0.2, "{c}");
        }
    }
}
