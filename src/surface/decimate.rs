//! Decimation of the weathered surface to a triangle budget, by
//! meshoptimizer's quadric edge collapse (the `meshopt` crate: Garland and
//! Heckbert 1997, with attribute quadrics after Hoppe 1999).
//!
//! Collapses move no vertex: every vertex kept is one of the input's, so the
//! colours and the field attributes of the survivors are carried over
//! exactly, and the attributes weigh in the error (a collapse across a
//! change of colour or of a mineral costs more than one across flat stone).
//! Collapses are topology preserving on a closed manifold, so the result
//! stays closed; normals are recomputed from the remaining triangles.

use crate::mesh::Mesh;
use glam::DVec3;
use std::collections::BTreeMap;

/// Weight of each albedo channel in the collapse error, against positions
/// normalized to the mesh's extent.
pub const COLOR_WEIGHT: f32 = 0.5;
/// Weight of each field attribute, normalized to its range over the mesh.
pub const FIELD_WEIGHT: f32 = 0.1;

/// Most attributes weighed in the error (meshoptimizer's limit): albedo
/// first, then the fields in name order.
pub const MAX_ATTRIBUTES: usize = 32;

/// Most times [`decimate`] starts again with more vertices locked.
pub const MAX_TRIES: usize = 6;

/// What [`decimate`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decimation {
    /// Triangles before and after.
    pub(crate) before: usize,
    pub(crate) after: usize,
    /// meshoptimizer's geometric error of the result, m (its relative
    /// error times the mesh's extent).
    pub(crate) error: f64,
}

impl Decimation {
    /// Nothing removed from a mesh of `triangles`.
    fn unchanged(triangles: usize) -> Self {
        Decimation {
            before: triangles,
            after: triangles,
            error: 0.0,
        }
    }
}

/// Reduces `mesh` to at most `target` triangles (no change where it has
/// that few already), keeping colours and attributes of the vertices that
/// remain and recomputing normals. Deterministic.
///
/// meshoptimizer does not check the link condition, so a collapse across a
/// handle thinner than the triangles around it (erosion opens such
/// tunnels) can pinch two sheets onto one edge or vertex. The result is
/// checked; where it is pinched, the input vertices within 2 rings of each
/// pinch are locked and the decimation run again from the input, doubling
/// the rings each time, at most [`MAX_TRIES`] times; if it still pinches,
/// the mesh is returned whole (with a warning) rather than broken. So a
/// closed manifold input gives a closed manifold result. meshoptimizer takes
/// vertices at one position for the two sides of an attribute seam and does
/// not close the mesh across them: the mesh must have no two vertices at
/// one point, as [`super::extract()`] and [`super::snap_unweathered`] ensure.
pub fn decimate(mesh: &Mesh, target: usize) -> (Mesh, Decimation) {
    let before = mesh.triangles.len();
    if target >= before || mesh.positions.is_empty() {
        return (mesh.clone(), Decimation::unchanged(before));
    }
    // Positions relative to the centre keep f32 precision for assets far
    // from the origin.
    let (lo, hi) = mesh.bounds().unwrap_or((DVec3::ZERO, DVec3::ZERO));
    let centre = (lo + hi) * 0.5;
    let extent = (hi - lo).max_element().max(f64::MIN_POSITIVE);
    let positions: Vec<[f32; 3]> = mesh
        .positions
        .iter()
        .map(|p| (*p - centre).as_vec3().to_array())
        .collect();
    let (attributes, weights) = attribute_stream(mesh);
    let stride = weights.len().max(1);
    let indices: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
    let mut locks = vec![false; mesh.positions.len()];
    let mut adjacency: Option<Vec<Vec<u32>>> = None;
    let mut relative_error = 0.0f32;
    let mut rings = 2;
    let mut kept;
    let mut tries = 0;
    loop {
        kept = meshopt::simplify_with_attributes_and_locks_decoder(
            &indices,
            &positions,
            &attributes,
            &weights,
            stride * std::mem::size_of::<f32>(),
            &locks,
            target * 3,
            f32::MAX,
            meshopt::SimplifyOptions::None,
            Some(&mut relative_error),
        );
        let defects = manifold_defects(&kept);
        if defects.is_empty() {
            break;
        }
        tries += 1;
        if tries > MAX_TRIES {
            tracing::warn!(
                "decimation to {target} triangles pinched the surface at {} vertices after {MAX_TRIES} tries; the surface is kept whole",
                defects.len()
            );
            return (mesh.clone(), Decimation::unchanged(before));
        }
        let adj = adjacency.get_or_insert_with(|| vertex_adjacency(mesh));
        lock_rings(&mut locks, adj, &defects, rings);
        rings *= 2;
    }
    let out = compact(mesh, &kept);
    let after = out.triangles.len();
    (
        out,
        Decimation {
            before,
            after,
            error: relative_error as f64 * extent,
        },
    )
}

/// Per-vertex attribute rows: albedo RGB, then each field scaled to [0, 1]
/// over the mesh, at most [`MAX_ATTRIBUTES`]; and their weights.
fn attribute_stream(mesh: &Mesh) -> (Vec<f32>, Vec<f32>) {
    let mut columns: Vec<(Vec<f32>, f32)> = Vec::new();
    if let Some(colors) = &mesh.colors {
        for c in 0..3 {
            columns.push((colors.iter().map(|v| v[c]).collect(), COLOR_WEIGHT));
        }
    }
    for values in mesh.attributes.values() {
        let (lo, hi) = values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let span = hi - lo;
        if !(span > 0.0 && span.is_finite()) {
            continue;
        }
        columns.push((
            values
                .iter()
                .map(|&v| if v.is_finite() { (v - lo) / span } else { 0.0 })
                .collect(),
            FIELD_WEIGHT,
        ));
    }
    // meshoptimizer weighs at most 32 attributes (and a row of 256 bytes).
    columns.truncate(MAX_ATTRIBUTES);
    let n = mesh.positions.len();
    let mut rows = Vec::with_capacity(n * columns.len());
    for i in 0..n {
        rows.extend(columns.iter().map(|(c, _)| c[i]));
    }
    (rows, columns.iter().map(|(_, w)| *w).collect())
}

/// The vertices of `indices` (triangles, three per) where the mesh is not a
/// closed, oriented 2-manifold: an end of a directed edge used other than
/// once each way, or a vertex whose triangles form more than one fan.
fn manifold_defects(indices: &[u32]) -> Vec<u32> {
    use std::collections::HashMap;
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(indices.len());
    // Around each vertex v, the link of each triangle (v, a, b) is a → b.
    let mut links: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    for t in indices.chunks_exact(3) {
        for k in 0..3 {
            let (v, a, b) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            *directed.entry((v, a)).or_insert(0) += 1;
            links.entry(v).or_default().push((a, b));
        }
    }
    let mut bad = std::collections::BTreeSet::new();
    for (&(a, b), &n) in &directed {
        if n != 1 || directed.get(&(b, a)) != Some(&1) {
            bad.insert(a);
            bad.insert(b);
        }
    }
    for (&v, fan) in &links {
        if bad.contains(&v) {
            continue;
        }
        // Edges are each used once each way here, so the links are
        // disjoint cycles: one fan is one cycle through every link.
        let next: HashMap<u32, u32> = fan.iter().copied().collect();
        let start = fan[0].0;
        let mut at = start;
        let mut steps = 0;
        while let Some(&n) = next.get(&at) {
            at = n;
            steps += 1;
            if at == start || steps > fan.len() {
                break;
            }
        }
        if at != start || steps != fan.len() {
            bad.insert(v);
        }
    }
    bad.into_iter().collect()
}

/// The neighbours of each vertex of `mesh`.
fn vertex_adjacency(mesh: &Mesh) -> Vec<Vec<u32>> {
    let mut adj = vec![Vec::new(); mesh.positions.len()];
    for t in &mesh.triangles {
        for k in 0..3 {
            adj[t[k] as usize].push(t[(k + 1) % 3]);
            adj[t[(k + 1) % 3] as usize].push(t[k]);
        }
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    adj
}

/// Locks every vertex within `rings` edges of `seeds`.
fn lock_rings(locks: &mut [bool], adj: &[Vec<u32>], seeds: &[u32], rings: usize) {
    let mut front: Vec<u32> = seeds.to_vec();
    for &s in seeds {
        locks[s as usize] = true;
    }
    for _ in 0..rings {
        let mut next = Vec::new();
        for &v in &front {
            for &n in &adj[v as usize] {
                if !locks[n as usize] {
                    locks[n as usize] = true;
                    next.push(n);
                }
            }
        }
        front = next;
    }
}

/// The vertices `indices` use, renumbered in order of first use, with their
/// data; normals recomputed.
fn compact(mesh: &Mesh, indices: &[u32]) -> Mesh {
    let mut map = vec![u32::MAX; mesh.positions.len()];
    let mut order = Vec::new();
    let triangles: Vec<[u32; 3]> = indices
        .chunks_exact(3)
        .map(|t| {
            [0, 1, 2].map(|k| {
                let v = t[k] as usize;
                if map[v] == u32::MAX {
                    map[v] = order.len() as u32;
                    order.push(v);
                }
                map[v]
            })
        })
        .collect();
    let pick = |data: &[f32]| order.iter().map(|&v| data[v]).collect::<Vec<f32>>();
    let positions: Vec<DVec3> = order.iter().map(|&v| mesh.positions[v]).collect();
    let normals = super::vertex_normals(&positions, &triangles);
    Mesh {
        colors: mesh
            .colors
            .as_ref()
            .map(|c| order.iter().map(|&v| c[v]).collect()),
        attributes: mesh
            .attributes
            .iter()
            .map(|(k, v)| (k.clone(), pick(v)))
            .collect::<BTreeMap<_, _>>(),
        normals: Some(normals),
        source_polygons: triangles.len(),
        provenance: mesh.provenance.clone(),
        positions,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere of `n` rings, closed, outward.
    fn sphere(n: u32) -> Mesh {
        let mut p = vec![DVec3::Y, -DVec3::Y];
        for i in 1..n {
            let th = std::f64::consts::PI * i as f64 / n as f64;
            for j in 0..2 * n {
                let ph = std::f64::consts::PI * j as f64 / n as f64;
                p.push(DVec3::new(
                    th.sin() * ph.cos(),
                    th.cos(),
                    -th.sin() * ph.sin(),
                ));
            }
        }
        let ring = |i: u32, j: u32| 2 + (i - 1) * 2 * n + (j % (2 * n));
        let mut t = Vec::new();
        for j in 0..2 * n {
            t.push([0, ring(1, j), ring(1, j + 1)]);
            t.push([1, ring(n - 1, j + 1), ring(n - 1, j)]);
            for i in 1..n - 1 {
                t.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                t.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
            }
        }
        Mesh::from_triangles(p, t)
    }

    fn edge_uses(m: &Mesh) -> BTreeMap<(u32, u32), i32> {
        let mut e = BTreeMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                // +1 for a→b, -1 for b→a: a closed oriented manifold sums to 0.
                let (key, s) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
                *e.entry(key).or_insert(0) += s * 10 + 1;
            }
        }
        e
    }

    #[test]
    fn reaches_the_budget_closed_and_keeps_vertex_data() {
        let mut m = sphere(40);
        let n = m.positions.len();
        m.colors = Some(
            m.positions
                .iter()
                .map(|p| glam::Vec3::splat(p.y as f32 * 0.5 + 0.5))
                .collect(),
        );
        m.attributes.insert(
            "iron".into(),
            m.positions.iter().map(|p| p.x as f32).collect(),
        );
        let (d, info) = decimate(&m, 500);
        assert!(info.after <= 500 && info.after > 400, "{info:?}");
        assert!(d.positions.len() < n);
        // Each edge used once each way: closed, manifold, consistently oriented.
        for (edge, uses) in edge_uses(&d) {
            assert_eq!(uses, 2, "edge {edge:?}");
        }
        // Attributes travel with their vertices.
        for (i, p) in d.positions.iter().enumerate() {
            assert!((d.attributes["iron"][i] - p.x as f32).abs() < 1e-6);
            assert!((d.colors.as_ref().unwrap()[i].x - (p.y as f32 * 0.5 + 0.5)).abs() < 1e-6);
            assert!((p.length() - 1.0).abs() < 1e-9, "vertices are the input's");
        }
        assert!(info.error > 0.0 && info.error < 0.1, "{info:?}");
        // Deterministic.
        assert_eq!(decimate(&m, 500).0, d);
    }

    #[test]
    fn a_budget_above_the_count_changes_nothing() {
        let m = sphere(8);
        let (d, info) = decimate(&m, 10_000);
        assert_eq!(d, m);
        assert_eq!(info.after, info.before);
    }
}
