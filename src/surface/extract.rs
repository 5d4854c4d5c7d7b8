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
//! parallel. Each crossed edge's vertex is made once, by the block that
//! holds the edge's lower end; blocks number their vertices in edge order,
//! one block after another in block order, so the mesh is the same whatever
//! the thread count.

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

/// A triangle corner within a block's work: the block that owns its edge,
/// as the offset bits (x 1, y 2, z 4) from the block doing the work, and,
/// for the block itself (0), the edge's rank among the edges it owns, else
/// the edge's code in the owner ([`edge_code`]).
type Corner = (u8, u16);

/// One block's triangles, and the codes of the crossed edges it owns with
/// their world positions, in increasing code.
struct BlockMesh {
    triangles: Vec<[Corner; 3]>,
    codes: Vec<u16>,
    positions: Vec<DVec3>,
}

/// The code of the lattice edge from local point `l` (each in 0..8) in
/// direction `dir` (1..8): unique within the block that owns the edge, the
/// one holding its lower end, and increasing in (l, dir).
fn edge_code(l: [i32; 3], dir: u8) -> u16 {
    ((((l[0] * 8 + l[1]) * 8 + l[2]) * 8) as u16) | dir as u16
}

/// The triangles of each Kuhn tetrahedron for each inside mask of its four
/// vertices (bit i: vertex i of the tetrahedron is inside), as corner pairs
/// of the cell, oriented counter-clockwise seen from outside.
type CaseTable = [[([[u8; 2]; 3], [[u8; 2]; 3], u8); 16]; 6];

fn case_table(tets: &[[u8; 4]; 6]) -> CaseTable {
    let mut table = [[([[0u8; 2]; 3], [[0u8; 2]; 3], 0u8); 16]; 6];
    for (tet, cases) in tets.iter().zip(table.iter_mut()) {
        for (mask, case) in cases.iter_mut().enumerate() {
            let is_in = |i: usize| mask & (1 << i) != 0;
            let inside: Vec<usize> = (0..4).filter(|&i| is_in(i)).collect();
            let outside: Vec<usize> = (0..4).filter(|&i| !is_in(i)).collect();
            let v = *tet;
            *case = match inside.len() {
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
                    let e = |i: usize| [v[p[0]], v[p[i]]];
                    // Seen from outside: away from a lone inside vertex,
                    // toward a lone outside one.
                    let tri = if inside.len() == 1 {
                        [e(1), e(2), e(3)]
                    } else {
                        [e(1), e(3), e(2)]
                    };
                    (tri, [[0; 2]; 3], 1)
                }
                2 => {
                    let mut p = [inside[0], inside[1], outside[0], outside[1]];
                    if !even(p) {
                        p.swap(2, 3);
                    }
                    let (i, j, k, l) = (v[p[0]], v[p[1]], v[p[2]], v[p[3]]);
                    let (a, b, c, d) = ([i, k], [i, l], [j, l], [j, k]);
                    ([a, b, c], [a, c, d], 2)
                }
                _ => ([[0; 2]; 3], [[0; 2]; 3], 0),
            };
        }
    }
    table
}

/// The triangles of a cell for each inside mask of its eight corners (bit
/// c: corner c is inside), gathered from its six tetrahedra.
type CellTable = Vec<Vec<[[u8; 2]; 3]>>;

fn cell_table(tets: &[[u8; 4]; 6], table: &CaseTable) -> CellTable {
    (0..256usize)
        .map(|cell_mask| {
            let mut tris = Vec::new();
            for (t, tet) in tets.iter().enumerate() {
                let mut mask = 0usize;
                for (i, &c) in tet.iter().enumerate() {
                    if cell_mask & (1 << c) != 0 {
                        mask |= 1 << i;
                    }
                }
                let (a, b, n) = table[t][mask];
                if n >= 1 {
                    tris.push(a);
                }
                if n == 2 {
                    tris.push(b);
                }
            }
            tris
        })
        .collect()
}

/// The triangles of one block of cells and the crossed edges it owns (those
/// whose lower end lies in its 8³ points).
fn block_triangles(
    tree: &Tree<f32>,
    transform: &Transform,
    iso: f32,
    origin: [i32; 3],
    cells: &CellTable,
) -> BlockMesh {
    let mut values = [0f32; 729];
    let at = |x: usize, y: usize, z: usize| (x * 9 + y) * 9 + z;
    // The block's own 8³ points and the first layer of its seven upper
    // neighbours, one tree descent per 8³ region.
    for r in 0..8u8 {
        let d = corner(r).map(|c| c as usize);
        let span = |k: usize| if d[k] == 0 { 0..8 } else { 8..9 };
        let region = [0, 1, 2].map(|k| origin[k] + 8 * d[k] as i32);
        match tree.leaf_or_value(region) {
            Ok(leaf) => {
                for x in span(0) {
                    for y in span(1) {
                        for z in span(2) {
                            let n = ((x & 7) << 6) | ((y & 7) << 3) | (z & 7);
                            values[at(x, y, z)] = leaf.values[n];
                        }
                    }
                }
            }
            Err(v) => {
                for x in span(0) {
                    for y in span(1) {
                        for z in span(2) {
                            values[at(x, y, z)] = v;
                        }
                    }
                }
            }
        }
    }
    let mut any_in = false;
    let mut any_out = false;
    for v in values.iter_mut() {
        if v.is_nan() {
            *v = iso;
        }
        if *v < iso {
            any_in = true;
        } else {
            any_out = true;
        }
    }
    let mut out = BlockMesh {
        triangles: Vec::new(),
        codes: Vec::new(),
        positions: Vec::new(),
    };
    if !(any_in && any_out) {
        return out;
    }
    // The owned crossed edges, in code order; `rank` of each by code.
    let mut rank = [u16::MAX; 4096];
    for x in 0..8 {
        for y in 0..8 {
            for z in 0..8 {
                let va = values[at(x, y, z)];
                for dir in 1..8u8 {
                    let d = corner(dir);
                    let (bx, by, bz) = (x + d[0] as usize, y + d[1] as usize, z + d[2] as usize);
                    let vb = values[at(bx, by, bz)];
                    if (va < iso) == (vb < iso) {
                        continue;
                    }
                    let (fa, fb) = (va as f64 - iso as f64, vb as f64 - iso as f64);
                    let t = (fa / (fa - fb)).clamp(T_MIN, 1.0 - T_MIN);
                    let l = [x as i32, y as i32, z as i32];
                    let p = DVec3::new(
                        (origin[0] + l[0]) as f64 + t * d[0] as f64,
                        (origin[1] + l[1]) as f64 + t * d[1] as f64,
                        (origin[2] + l[2]) as f64 + t * d[2] as f64,
                    );
                    let code = edge_code(l, dir);
                    rank[code as usize] = out.codes.len() as u16;
                    out.codes.push(code);
                    out.positions
                        .push(DVec3::from(transform.index_to_world(p.to_array())));
                }
            }
        }
    }
    for x in 0..8 {
        for y in 0..8 {
            for z in 0..8 {
                let mut cell_mask = 0u8;
                let mut cv = [0f32; 8];
                for (c, v) in cv.iter_mut().enumerate() {
                    let d = corner(c as u8);
                    *v = values[at(x + d[0] as usize, y + d[1] as usize, z + d[2] as usize)];
                    if *v < iso {
                        cell_mask |= 1 << c;
                    }
                }
                if cell_mask == 0 || cell_mask == 255 {
                    continue;
                }
                let cell = [x as i32, y as i32, z as i32];
                let key = |e: [u8; 2]| -> Corner {
                    let (lo, hi) = if e[0] & e[1] == e[0] {
                        (e[0], e[1])
                    } else {
                        (e[1], e[0])
                    };
                    let c = corner(lo);
                    let l = [cell[0] + c[0], cell[1] + c[1], cell[2] + c[2]];
                    let owner =
                        (l[0] >= 8) as u8 | ((l[1] >= 8) as u8) << 1 | ((l[2] >= 8) as u8) << 2;
                    let code = edge_code(l.map(|v| v % 8), lo ^ hi);
                    if owner == 0 {
                        (0, rank[code as usize])
                    } else {
                        (owner, code)
                    }
                };
                for tri in &cells[cell_mask as usize] {
                    out.triangles.push(tri.map(key));
                }
            }
        }
    }
    out
}

/// The zero set (`iso`) of `tree`, a level set or any scalar grid where
/// values below `iso` are inside, in world coordinates of `transform`.
///
/// Each crossed edge's vertex is made once, by the block that owns the
/// edge; blocks number their vertices in code order, one after another in
/// block order, so the mesh is the same whatever the thread count.
pub fn extract(tree: &Tree<f32>, transform: &Transform, iso: f32) -> Extracted {
    let tets = tetrahedra();
    let cells = cell_table(&tets, &case_table(&tets));
    let list = blocks(tree, iso);
    let parts: Vec<BlockMesh> = list
        .par_iter()
        .map(|&o| block_triangles(tree, transform, iso, o, &cells))
        .collect();
    let (mut offsets, mut tri_offsets) = (
        Vec::with_capacity(parts.len()),
        Vec::with_capacity(parts.len()),
    );
    let (mut total, mut total_tris) = (0u32, 0usize);
    for p in &parts {
        offsets.push(total);
        tri_offsets.push(total_tris);
        total += p.codes.len() as u32;
        total_tris += p.triangles.len();
    }
    // The global index of a corner of block `b`'s triangle; u32::MAX where
    // the owner is not among the blocks (made below).
    let id = |b: usize, (owner, code): Corner| -> u32 {
        if owner == 0 {
            return offsets[b] + code as u32;
        }
        let d = corner(owner);
        let o = list[b];
        let target = [o[0] + 8 * d[0], o[1] + 8 * d[1], o[2] + 8 * d[2]];
        list.binary_search(&target)
            .ok()
            .and_then(|ob| {
                parts[ob]
                    .codes
                    .binary_search(&code)
                    .ok()
                    .map(|r| offsets[ob] + r as u32)
            })
            .unwrap_or(u32::MAX)
    };
    let mut triangles = vec![[0u32; 3]; total_tris];
    {
        let mut slices = Vec::with_capacity(parts.len());
        let mut rest = triangles.as_mut_slice();
        for p in &parts {
            let (head, tail) = rest.split_at_mut(p.triangles.len());
            slices.push(head);
            rest = tail;
        }
        slices.into_par_iter().enumerate().for_each(|(b, out)| {
            for (t, src) in out.iter_mut().zip(&parts[b].triangles) {
                *t = src.map(|c| id(b, c));
            }
        });
    }
    let mut positions: Vec<DVec3> = Vec::with_capacity(total as usize);
    for p in &parts {
        positions.extend_from_slice(&p.positions);
    }
    // Edges whose owner block was not listed: made here, once each.
    if triangles.iter().flatten().any(|&i| i == u32::MAX) {
        let key = |b: usize, (owner, code): Corner| -> EdgeKey {
            let d = corner(owner);
            let o = list[b];
            let l = [
                (code >> 9) as i32 & 7,
                (code >> 6) as i32 & 7,
                (code >> 3) as i32 & 7,
            ];
            (
                [
                    o[0] + 8 * d[0] + l[0],
                    o[1] + 8 * d[1] + l[1],
                    o[2] + 8 * d[2] + l[2],
                ],
                (code & 7) as u8,
            )
        };
        let mut stray = Vec::new();
        for (b, p) in parts.iter().enumerate() {
            for (k, t) in p.triangles.iter().enumerate() {
                for (j, c) in t.iter().enumerate() {
                    if triangles[tri_offsets[b] + k][j] == u32::MAX {
                        stray.push(key(b, *c));
                    }
                }
            }
        }
        stray.sort_unstable();
        stray.dedup();
        for (l, dir) in &stray {
            let d = corner(*dir);
            let e = [l[0] + d[0], l[1] + d[1], l[2] + d[2]];
            let clean = |v: f32| if v.is_nan() { iso } else { v };
            let (va, vb) = (
                clean(tree.get(*l)) as f64 - iso as f64,
                clean(tree.get(e)) as f64 - iso as f64,
            );
            let t = (va / (va - vb)).clamp(T_MIN, 1.0 - T_MIN);
            let p = [0, 1, 2].map(|k| l[k] as f64 + t * d[k] as f64);
            positions.push(DVec3::from(transform.index_to_world(p)));
        }
        for (b, p) in parts.iter().enumerate() {
            for (k, t) in p.triangles.iter().enumerate() {
                for (j, c) in t.iter().enumerate() {
                    let slot = &mut triangles[tri_offsets[b] + k][j];
                    if *slot == u32::MAX {
                        *slot = total + stray.binary_search(&key(b, *c)).map_or(0, |i| i as u32);
                    }
                }
            }
        }
    }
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
