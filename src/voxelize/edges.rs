//! The triangles across each edge of a mesh, from the crate's edge table
//! ([`crate::mesh::sorted_sides`]), shared by the pseudo-normals and the
//! sign checks.

use crate::mesh::sorted_sides;

/// For each triangle side (a-b, b-c, c-a): the triangle across a consistently
/// oriented manifold edge, or `None` on a boundary, non-manifold or
/// inconsistently oriented edge.
pub struct Edges {
    pub(crate) across: Vec<[Option<u32>; 3]>,
    /// Edges used by exactly one triangle, as (low, high) vertex index.
    pub(crate) boundary: Vec<(u32, u32)>,
    /// Some edge is used by three or more triangles, or twice in one direction.
    pub(crate) defective: bool,
}

impl Edges {
    pub fn new(indices: &[[u32; 3]]) -> Self {
        let sides = sorted_sides(indices);
        let mut across = vec![[None; 3]; indices.len()];
        let mut boundary = Vec::new();
        let mut defective = false;
        for run in sides.chunk_by(|x, y| x.key == y.key) {
            match run {
                [one] => boundary.push(one.ends()),
                [x, y] if x.forward != y.forward && x.ends().0 != x.ends().1 => {
                    across[x.face as usize][x.side as usize] = Some(y.face);
                    across[y.face as usize][y.side as usize] = Some(x.face);
                }
                _ => defective = true,
            }
        }
        Edges {
            across,
            boundary,
            defective,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tetrahedron_is_closed_and_a_flipped_face_is_defective() {
        let tet = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let e = Edges::new(&tet);
        assert!(!e.defective && e.boundary.is_empty());
        assert!(e.across.iter().all(|a| a.iter().all(Option::is_some)));
        let flipped = [[0, 1, 2], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        assert!(Edges::new(&flipped).defective);
        let open = Edges::new(&tet[..3]);
        assert_eq!(open.boundary.len(), 3);
    }
}
