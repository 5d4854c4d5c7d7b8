//! The zero set of a level set as a closed, manifold, consistently oriented
//! triangle mesh: marching tetrahedra on the voxel-centre lattice.
//!
//! Each cell of eight voxel centres is cut into six tetrahedra along its main
//! diagonal (Kuhn's triangulation: the tetrahedron of the path (0,0,0) → e_a →
//! e_a + e_b → (1,1,1) for each order (a, b, c) of the axes). Neighbouring
//! cells cut their shared faces the same way, so the tetrahedra form one
//! simplicial complex of space, and the zero set of the linear interpolant
//! over it is a closed 2-manifold wherever no lattice value is exactly zero.
//! Values ≥ 0 count as outside, which makes that hold for any input. A vertex
//! lies on each lattice edge whose ends change sign, at the zero of the
//! linear interpolation, and is shared by every triangle that crosses that
//! edge: the mesh has no cracks. Triangles are oriented by the tetrahedron's
//! orientation (an exact integer determinant), counter-clockwise seen from
//! outside (from positive values).
//!
//! Marching cubes' case table leaves holes or non-manifold edges in its
//! ambiguous cases unless they are resolved consistently, and dual methods
//! (surface nets, dual contouring, OpenVDB's volumeToMesh) put one vertex per
//! cell and can join separate sheets at a non-manifold vertex; the
//! tetrahedral cut cannot do either, at the cost of about twice the
//! triangles of marching cubes. Vertices are on the input's own zero set up
//! to the interpolation's error: for an exact signed distance that is far
//! below a voxel on smooth parts, so detail is kept at any voxel size.
//!
//! Work is split by 8³ blocks of cells (every block that touches a leaf, and
//! the blocks along tiles that border a region of the other sign), run in
//! parallel; vertices are numbered by sorting their edges, so the mesh is the
//! same whatever the thread count.

use crate::volume::tree::{Leaf, Lower, Node, RootEntry, Tree, Upper};
use crate::volume::Transform;
use glam::DVec3;
use rayon::prelude::*;

/// Least distance of a vertex from either end of its lattice edge, in
/// voxels. A lattice value of exactly zero (a voxel centre on a plane of the
/// input, such as a flat base) would put the vertex of every edge that ends
/// there on one point: distinct edges get distinct points, so no triangle
/// collapses and no two vertices coincide (which decimation takes for an
/// attribute seam).
pub const T_MIN: f64 = 1e-3;

/// A lattice edge: its lower end and its direction (bits x = 1, y = 2, z = 4).
type EdgeKey = ([i32; 3], u8);

/// One block's triangles (as edge keys) and its crossed edges' positions.
type BlockMesh = (Vec<[EdgeKey; 3]>, Vec<(EdgeKey, DVec3)>);

/// The triangle mesh of a level set's zero set, in world coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Extracted {
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// The six Kuhn tetrahedra of a unit cell, as corner numbers (bit 0 x, bit 1
/// y, bit 2 z), each positively oriented.
fn tetrahedra() -> [[u8; 4]; 6] {
    let orders = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    orders.map(|[a, b, _]| {
        let v1 = 1u8 << a;
        let v2 = v1 | (1u8 << b);
        let t = [0u8, v1, v2, 7];
        if orientation(t) > 0 {
            t
        } else {
            [0, v1, 7, v2]
        }
    })
}

fn corner(c: u8) -> [i32; 3] {
    [(c & 1) as i32, ((c >> 1) & 1) as i32, ((c >> 2) & 1) as i32]
}

/// Sign of the determinant of the tetrahedron's edge vectors.
fn orientation(t: [u8; 4]) -> i32 {
    let p = t.map(corner);
    let e = |i: usize| [0, 1, 2].map(|d| p[i][d] - p[0][d]);
    let (a, b, c) = (e(1), e(2), e(3));
    a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
}

/// Parity of a permutation of 0..4: true when even.
fn even(p: [usize; 4]) -> bool {
    let mut inv = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            if p[i] > p[j] {
                inv += 1;
            }
        }
    }
    inv % 2 == 0
}

/// The key of the edge between corners `a` and `b` of the cell at `cell`.
fn edge_key(cell: [i32; 3], a: u8, b: u8) -> EdgeKey {
    let (lo, hi) = if a & b == a { (a, b) } else { (b, a) };
    let l = corner(lo);
    ([cell[0] + l[0], cell[1] + l[1], cell[2] + l[2]], lo ^ hi)
}

/// The regions of a tree that hold values: leaves (size 8) and tiles (8 at
/// a lower node, 128 at an upper node, 4096 at the root), as (origin, size,
/// Some(tile value) or None for a leaf).
fn regions<T: crate::volume::VoxelValue>(tree: &Tree<T>) -> Vec<([i32; 3], i32, Option<T>)> {
    let mut out = Vec::new();
    for (key, entry) in &tree.root {
        match entry {
            RootEntry::Tile { value, .. } => out.push((*key, 4096, Some(*value))),
            RootEntry::Child(u) => upper_regions(u, &mut out),
        }
    }
    out
}

fn upper_regions<T: crate::volume::VoxelValue>(
    u: &Upper<T>,
    out: &mut Vec<([i32; 3], i32, Option<T>)>,
) {
    for n in 0..Upper::<T>::NUM {
        let o = crate::volume::tree::cell_origin(u.origin, n, 5, 7);
        match &u.children[n] {
            Some(l) => lower_regions(l, out),
            None => out.push((o, 128, Some(u.tiles[n]))),
        }
    }
}

fn lower_regions<T: crate::volume::VoxelValue>(
    l: &Lower<T>,
    out: &mut Vec<([i32; 3], i32, Option<T>)>,
) {
    for n in 0..Lower::<T>::NUM {
        match &l.children[n] {
            Some(leaf) => out.push((Node::origin(&**leaf as &Leaf<T>), 8, None)),
            None => {
                let o = crate::volume::tree::cell_origin(l.origin, n, 4, 3);
                out.push((o, 8, Some(l.tiles[n])));
            }
        }
    }
}

/// The 8³ blocks of cells (by origin) that may hold a sign change.
fn blocks(tree: &Tree<f32>, iso: f32) -> Vec<[i32; 3]> {
    let outside_bg = tree.background >= iso;
    let mut out = Vec::new();
    for (o, size, tile) in regions(tree) {
        let inside = match tile {
            None => {
                // Every cell with a corner in the leaf has its lower corner in
                // the leaf's block or one of its seven lower neighbours.
                for c in 0..8u8 {
                    let d = corner(c);
                    out.push([o[0] - 8 * d[0], o[1] - 8 * d[1], o[2] - 8 * d[2]]);
                }
                continue;
            }
            Some(v) => v < iso,
        };
        if inside != outside_bg && size == 4096 {
            continue;
        }
        // A tile of one sign changes sign only at its border, against a
        // region of the other sign: the blocks along its border.
        if inside == outside_bg {
            let n = size / 8;
            for x in -1..n {
                for y in -1..n {
                    for z in -1..n {
                        let on_shell = [x, y, z].iter().any(|&c| c == -1 || c == 0 || c == n - 1);
                        if on_shell {
                            out.push([o[0] + 8 * x, o[1] + 8 * y, o[2] + 8 * z]);
                        }
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The triangles of one block of cells, as edge keys, with each crossed
/// edge's position (index space).
fn block_triangles(tree: &Tree<f32>, iso: f32, origin: [i32; 3], tets: &[[u8; 4]; 6]) -> BlockMesh {
    let mut values = [0f32; 729];
    let at = |x: usize, y: usize, z: usize| (x * 9 + y) * 9 + z;
    let mut any_in = false;
    let mut any_out = false;
    for x in 0..9 {
        for y in 0..9 {
            for z in 0..9 {
                let v = tree.get([
                    origin[0] + x as i32,
                    origin[1] + y as i32,
                    origin[2] + z as i32,
                ]);
                let v = if v.is_nan() { iso } else { v };
                values[at(x, y, z)] = v;
                if v < iso {
                    any_in = true;
                } else {
                    any_out = true;
                }
            }
        }
    }
    let mut tris = Vec::new();
    let mut verts = Vec::new();
    if !(any_in && any_out) {
        return (tris, verts);
    }
    for x in 0..8 {
        for y in 0..8 {
            for z in 0..8 {
                let cv: [f32; 8] = std::array::from_fn(|c| {
                    let d = corner(c as u8);
                    values[at(x + d[0] as usize, y + d[1] as usize, z + d[2] as usize)]
                });
                let ins = cv.iter().filter(|&&v| v < iso).count();
                if ins == 0 || ins == 8 {
                    continue;
                }
                let cell = [
                    origin[0] + x as i32,
                    origin[1] + y as i32,
                    origin[2] + z as i32,
                ];
                let mut vertex = |a: u8, b: u8| -> EdgeKey {
                    let key = edge_key(cell, a, b);
                    let (va, vb) = (
                        cv[a as usize] as f64 - iso as f64,
                        cv[b as usize] as f64 - iso as f64,
                    );
                    let t = (va / (va - vb)).clamp(T_MIN, 1.0 - T_MIN);
                    let pa = corner(a);
                    let pb = corner(b);
                    let p = DVec3::new(
                        cell[0] as f64 + pa[0] as f64 + t * (pb[0] - pa[0]) as f64,
                        cell[1] as f64 + pa[1] as f64 + t * (pb[1] - pa[1]) as f64,
                        cell[2] as f64 + pa[2] as f64 + t * (pb[2] - pa[2]) as f64,
                    );
                    verts.push((key, p));
                    key
                };
                for tet in tets {
                    let inside: Vec<usize> =
                        (0..4).filter(|&i| cv[tet[i] as usize] < iso).collect();
                    let outside: Vec<usize> =
                        (0..4).filter(|&i| cv[tet[i] as usize] >= iso).collect();
                    match inside.len() {
                        1 | 3 => {
                            // The lone vertex and the other three, as an even
                            // permutation of the tetrahedron.
                            let lone = if inside.len() == 1 {
                                inside[0]
                            } else {
                                outside[0]
                            };
                            let rest: Vec<usize> = (0..4).filter(|&i| i != lone).collect();
                            let mut p = [lone, rest[0], rest[1], rest[2]];
                            if !even(p) {
                                p.swap(2, 3);
                            }
                            let v = *tet;
                            let e = |i: usize| (v[p[0]], v[p[i]]);
                            let (a, b, c) = (e(1), e(2), e(3));
                            let (ka, kb, kc) =
                                (vertex(a.0, a.1), vertex(b.0, b.1), vertex(c.0, c.1));
                            // Seen from outside: away from a lone inside
                            // vertex, toward a lone outside one.
                            if inside.len() == 1 {
                                tris.push([ka, kb, kc]);
                            } else {
                                tris.push([ka, kc, kb]);
                            }
                        }
                        2 => {
                            let mut p = [inside[0], inside[1], outside[0], outside[1]];
                            if !even(p) {
                                p.swap(2, 3);
                            }
                            let v = *tet;
                            let (i, j, k, l) = (v[p[0]], v[p[1]], v[p[2]], v[p[3]]);
                            let a = vertex(i, k);
                            let b = vertex(i, l);
                            let c = vertex(j, l);
                            let d = vertex(j, k);
                            tris.push([a, b, c]);
                            tris.push([a, c, d]);
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    (tris, verts)
}

/// The zero set (`iso`) of `tree`, a level set or any scalar grid where
/// values below `iso` are inside, in world coordinates of `transform`.
pub fn extract(tree: &Tree<f32>, transform: &Transform, iso: f32) -> Extracted {
    let tets = tetrahedra();
    let list = blocks(tree, iso);
    let parts: Vec<BlockMesh> = list
        .par_iter()
        .map(|&o| block_triangles(tree, iso, o, &tets))
        .collect();
    let mut verts: Vec<(EdgeKey, DVec3)> = parts.iter().flat_map(|p| p.1.iter().copied()).collect();
    verts.par_sort_unstable_by(|a, b| a.0.cmp(&b.0));
    verts.dedup_by(|a, b| a.0 == b.0);
    let id = |k: &EdgeKey| -> u32 {
        verts
            .binary_search_by(|v| v.0.cmp(k))
            .map_or(0, |i| i as u32)
    };
    let triangles: Vec<[u32; 3]> = parts
        .par_iter()
        .flat_map_iter(|p| p.0.iter().map(|t| [id(&t[0]), id(&t[1]), id(&t[2])]))
        .collect();
    let positions = verts
        .par_iter()
        .map(|(_, p)| DVec3::from(transform.index_to_world(p.to_array())))
        .collect();
    Extracted {
        positions,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::volume::{Grid, GridData};

    fn sphere(radius: f64, h: f64) -> Grid {
        Grid::level_set_sphere("s", radius, [0.1, -0.05, 0.02], h, 3.0)
    }

    #[test]
    fn kuhn_tetrahedra_fill_the_cell_positively() {
        let t = tetrahedra();
        for tet in t {
            assert_eq!(orientation(tet), 1);
        }
    }

    #[test]
    fn a_sphere_is_closed_oriented_and_on_the_zero_set() {
        let h = 0.05;
        let g = sphere(0.5, h);
        let GridData::Float(tree) = &g.data else {
            panic!()
        };
        let m = extract(tree, &g.transform, 0.0);
        let mesh = Mesh::from_triangles(m.positions.clone(), m.triangles.clone());
        let topo = mesh.topology();
        assert_eq!(topo.boundary_edges, 0);
        assert_eq!(topo.non_manifold_edges, 0);
        assert!(topo.watertight);
        // Consistent orientation: every directed edge is used once.
        let mut directed: Vec<(u32, u32)> = m
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .collect();
        directed.sort_unstable();
        let n = directed.len();
        directed.dedup();
        assert_eq!(directed.len(), n);
        for p in &m.positions {
            let r = (*p - DVec3::new(0.1, -0.05, 0.02)).length();
            assert!((r - 0.5).abs() < 0.1 * h, "{r}");
        }
        // Outward: the signed volume is the sphere's.
        let vol: f64 = m
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        let want = 4.0 / 3.0 * std::f64::consts::PI * 0.125;
        assert!((vol - want).abs() < 0.01 * want, "{vol} {want}");
    }
}
