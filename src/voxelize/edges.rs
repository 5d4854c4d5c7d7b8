//! The edge table of a triangle mesh by vertex index, built once by sorting
//! (no hashing) and shared by the pseudo-normals and the sign-risk map.

use rayon::prelude::*;

/// For each triangle side (a-b, b-c, c-a): the triangle across a consistently
/// oriented manifold edge, or `None` on a boundary, non-manifold or
/// inconsistently oriented edge.
pub struct Edges {
    pub across: Vec<[Option<u32>; 3]>,
    /// Edges used by exactly one triangle, as (low, high) vertex index.
    pub boundary: Vec<(u32, u32)>,
    /// Some edge is used by three or more triangles, or twice in one direction.
    pub defective: bool,
}

impl Edges {
    pub fn new(indices: &[[u32; 3]]) -> Self {
        // (edge key, triangle, side, direction a<b)
        let mut sides: Vec<(u64, u32, u8, bool)> = indices
            .par_iter()
            .enumerate()
            .flat_map_iter(|(ti, t)| {
                (0..3u8).map(move |k| {
                    let (a, b) = (t[k as usize], t[(k as usize + 1) % 3]);
                    let (lo, hi) = (a.min(b), a.max(b));
                    (((lo as u64) << 32) | hi as u64, ti as u32, k, a < b)
                })
            })
            .collect();
        sides.par_sort_unstable();
        let mut across = vec![[None; 3]; indices.len()];
        let mut boundary = Vec::new();
        let mut defective = false;
        for run in sides.chunk_by(|x, y| x.0 == y.0) {
            match run {
                [one] => boundary.push(((one.0 >> 32) as u32, one.0 as u32)),
                [x, y] if x.3 != y.3 && (x.0 >> 32) != (x.0 & 0xffff_ffff) => {
                    across[x.1 as usize][x.2 as usize] = Some(y.1);
                    across[y.1 as usize][y.2 as usize] = Some(x.1);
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
