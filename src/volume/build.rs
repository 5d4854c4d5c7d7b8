//! Bulk construction of a tree from whole leaves and leaf-sized tiles, for
//! producers (the voxelizer, the slab resampler) that already hold their data
//! in 8³ blocks. Much faster than setting voxels one by one.

use super::tree::{Internal, Leaf, Lower, Node, RootEntry, Tree, Upper};
use super::{Coord, VoxelValue};

/// Slot of the child holding `ijk` in a node of `2^log2` children of side
/// `2^child_log2`.
fn slot(ijk: Coord, log2: u32, child_log2: u32) -> usize {
    let m = (1i32 << log2) - 1;
    let x = ((ijk[0] >> child_log2) & m) as usize;
    let y = ((ijk[1] >> child_log2) & m) as usize;
    let z = ((ijk[2] >> child_log2) & m) as usize;
    (x << (2 * log2)) | (y << log2) | z
}

fn align(ijk: Coord, log2: u32) -> Coord {
    let m = !((1i32 << log2) - 1);
    [ijk[0] & m, ijk[1] & m, ijk[2] & m]
}

impl<T: VoxelValue> Tree<T> {
    /// The lower (16³) node that holds `ijk`, created (filled with the
    /// background, inactive) if missing.
    fn lower_mut(&mut self, ijk: Coord) -> &mut Lower<T> {
        let key = align(ijk, 12);
        let bg = self.background;
        let entry = self.root.entry(key).or_insert(RootEntry::Tile {
            value: bg,
            active: false,
        });
        if let RootEntry::Tile { value, active } = *entry {
            *entry = RootEntry::Child(Box::new(Upper::filled(key, value, active)));
        }
        let RootEntry::Child(upper) = entry else {
            unreachable!("just made a child")
        };
        let n = slot(ijk, 5, 7);
        if !upper.is_child(n) {
            let (v, a) = (upper.tiles[n], upper.is_value_on(n));
            upper.set_child(n, Internal::filled(align(ijk, 7), v, a));
        }
        match upper.children[n].as_deref_mut() {
            Some(lower) => lower,
            None => unreachable!("child slot set above"),
        }
    }

    /// Puts a whole leaf in the tree, replacing whatever was at its place.
    /// The leaf's origin must be a multiple of 8.
    pub fn insert_leaf(&mut self, leaf: Leaf<T>) {
        debug_assert_eq!(leaf.origin, align(leaf.origin, 3));
        let n = slot(leaf.origin, 4, 3);
        self.lower_mut(leaf.origin).set_child(n, leaf);
    }

    /// Makes the 8³ block at `origin` (a multiple of 8) one tile of the lower
    /// node that holds it.
    pub fn set_leaf_tile(&mut self, origin: Coord, value: T, active: bool) {
        let n = slot(origin, 4, 3);
        self.lower_mut(origin).set_tile(n, value, active);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inserted_leaves_and_tiles_read_back() {
        let mut t = Tree::new(3.0f32);
        let mut leaf = Leaf::filled([-8, 16, 4088], -3.0, false);
        leaf.set([-3, 17, 4090], 1.5, true);
        t.insert_leaf(leaf);
        t.set_leaf_tile([-16, 16, 4088], -3.0, false);
        assert_eq!(t.probe([-3, 17, 4090]), (1.5, true));
        assert_eq!(t.probe([-4, 17, 4090]), (-3.0, false));
        assert_eq!(t.probe([-10, 20, 4095]), (-3.0, false));
        assert_eq!(t.probe([-17, 20, 4095]), (3.0, false));
        assert_eq!(t.active_voxel_count(), 1);
        assert_eq!(t.leaf_count(), 1);
    }
}
