//! Edge and connectivity figures of a triangle mesh, by vertex index.
//!
//! An edge is an unordered pair of vertex indices. A boundary edge is used by
//! exactly one triangle, a non-manifold edge by three or more. A mesh is
//! watertight when every edge is used by exactly two triangles (the definition
//! trimesh and libigl use). Components are connected components of triangles
//! sharing a vertex.

use super::Mesh;
use rayon::prelude::*;
use serde::Serialize;

/// Figures reported by `stoneweather inspect`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct TopologyStats {
    pub unreferenced_vertices: usize,
    pub boundary_edges: usize,
    pub non_manifold_edges: usize,
    pub components: usize,
    pub degenerate_triangles: usize,
    pub watertight: bool,
}

/// One side of a face (triangle or quad): side `side` runs from corner
/// `side` to the next corner. `key` is the undirected edge it lies on,
/// `low << 32 | high` by vertex index, and `forward` says whether the side
/// runs from the low vertex to the high one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Side {
    pub(crate) key: u64,
    pub(crate) face: u32,
    pub(crate) side: u8,
    pub(crate) forward: bool,
}

impl Side {
    /// The edge's two vertices, low first.
    pub fn ends(&self) -> (u32, u32) {
        ((self.key >> 32) as u32, self.key as u32)
    }
}

/// Every side of every face, sorted by edge (then face and side), so that
/// each run of equal keys holds the faces around one edge: the one edge
/// table of the crate, built by sorting rather than hashing, in an order
/// that does not depend on the thread count.
pub fn sorted_sides<const N: usize>(faces: &[[u32; N]]) -> Vec<Side> {
    let mut sides: Vec<Side> = faces
        .par_iter()
        .enumerate()
        .flat_map_iter(|(f, face)| {
            (0..N).map(move |k| {
                let (a, b) = (face[k], face[(k + 1) % N]);
                let (lo, hi) = (a.min(b), a.max(b));
                Side {
                    key: (u64::from(lo) << 32) | u64::from(hi),
                    face: f as u32,
                    side: k as u8,
                    forward: a < b,
                }
            })
        })
        .collect();
    sides.par_sort_unstable();
    sides
}

/// Each distinct edge of `faces`, low vertex first, with the number of face
/// sides on it, in edge order.
pub fn edge_uses<const N: usize>(faces: &[[u32; N]]) -> Vec<((u32, u32), usize)> {
    sorted_sides(faces)
        .chunk_by(|x, y| x.key == y.key)
        .map(|run| (run[0].ends(), run.len()))
        .collect()
}

/// The edges of a triangle mesh, one entry per triangle side that joins two
/// distinct vertices, sorted, so that runs of equal entries give the edge's
/// use count.
pub struct Topology {
    edges: Vec<u64>,
}

impl Topology {
    pub fn new(mesh: &Mesh) -> Self {
        let edges = sorted_sides(&mesh.triangles)
            .into_iter()
            .filter(|s| s.ends().0 != s.ends().1)
            .map(|s| s.key)
            .collect();
        Topology { edges }
    }

    /// Each distinct edge with the number of triangles using it.
    pub fn edge_uses(&self) -> impl Iterator<Item = ((u32, u32), usize)> + '_ {
        self.edges.chunk_by(|a, b| a == b).map(|run| {
            let e = run[0];
            (((e >> 32) as u32, e as u32), run.len())
        })
    }

    pub fn stats(&self, mesh: &Mesh) -> TopologyStats {
        let mut boundary = 0;
        let mut non_manifold = 0;
        for (_, uses) in self.edge_uses() {
            match uses {
                1 => boundary += 1,
                2 => {}
                _ => non_manifold += 1,
            }
        }
        let n = mesh.positions.len();
        let mut referenced = vec![false; n];
        let mut dsu = DisjointSets::new(n);
        for t in &mesh.triangles {
            for &i in t {
                referenced[i as usize] = true;
            }
            dsu.union(t[0], t[1]);
            dsu.union(t[1], t[2]);
        }
        let unreferenced = referenced.iter().filter(|&&r| !r).count();
        let components = (0..n as u32)
            .filter(|&i| referenced[i as usize] && dsu.find(i) == i)
            .count();
        let degenerate = mesh
            .triangles
            .iter()
            .filter(|t| is_degenerate(mesh, t))
            .count();
        TopologyStats {
            unreferenced_vertices: unreferenced,
            boundary_edges: boundary,
            non_manifold_edges: non_manifold,
            components,
            degenerate_triangles: degenerate,
            watertight: boundary == 0 && non_manifold == 0,
        }
    }
}

/// A triangle is degenerate when two of its indices coincide or its area is
/// zero relative to its longest edge: |e0 x e1| <= 1e-12 * max|e|^2.
fn is_degenerate(mesh: &Mesh, t: &[u32; 3]) -> bool {
    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
        return true;
    }
    let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
    let (e0, e1, e2) = (b - a, c - a, c - b);
    let longest = e0
        .length_squared()
        .max(e1.length_squared())
        .max(e2.length_squared());
    e0.cross(e1).length() <= 1e-12 * longest
}

/// Union-find over `0..n` with path halving and union by size (shared by the
/// topology figures and the voxelizer's sign checks).
pub struct DisjointSets {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl DisjointSets {
    pub fn new(n: usize) -> Self {
        DisjointSets {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = p;
        }
        x
    }

    pub fn union(&mut self, a: u32, b: u32) {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        if self.size[ra as usize] < self.size[rb as usize] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb as usize] = ra;
        self.size[ra as usize] += self.size[rb as usize];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn mesh(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Mesh {
        Mesh::from_triangles(positions, triangles)
    }

    fn tetrahedron() -> Mesh {
        mesh(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    }

    #[test]
    fn closed_tetrahedron_is_watertight() {
        let s = tetrahedron().topology();
        assert_eq!(s.boundary_edges, 0);
        assert_eq!(s.non_manifold_edges, 0);
        assert_eq!(s.components, 1);
        assert!(s.watertight);
    }

    #[test]
    fn removing_a_face_opens_three_boundary_edges() {
        let mut m = tetrahedron();
        m.triangles.pop();
        let s = m.topology();
        assert_eq!(s.boundary_edges, 3);
        assert!(!s.watertight);
    }

    #[test]
    fn three_fins_on_one_edge_are_non_manifold() {
        let m = mesh(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::NEG_Y],
            vec![[0, 1, 2], [0, 1, 3], [0, 1, 4]],
        );
        let s = m.topology();
        assert_eq!(s.non_manifold_edges, 1);
        assert_eq!(s.boundary_edges, 6);
    }

    #[test]
    fn unreferenced_vertices_and_components_are_counted() {
        let mut m = tetrahedron();
        let base = m.positions.len() as u32;
        m.positions.extend([
            DVec3::splat(5.0),
            DVec3::new(6.0, 5.0, 5.0),
            DVec3::new(5.0, 6.0, 5.0),
        ]);
        m.positions.push(DVec3::splat(9.0));
        m.triangles.push([base, base + 1, base + 2]);
        let s = m.topology();
        assert_eq!(s.components, 2);
        assert_eq!(s.unreferenced_vertices, 1);
    }

    #[test]
    fn collinear_and_repeated_triangles_are_degenerate() {
        let m = mesh(
            vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0, DVec3::Y],
            vec![[0, 1, 2], [0, 0, 3], [0, 1, 3]],
        );
        assert_eq!(m.topology().degenerate_triangles, 2);
    }
}
