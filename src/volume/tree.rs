//! The sparse tree: root map → 32³ upper nodes → 16³ lower nodes → 8³ leaves,
//! OpenVDB's `5-4-3` configuration.
//!
//! Inside a node of side `2^L` children, child `(x, y, z)` (local, `0..2^L`)
//! has bit index `(x << 2L) | (y << L) | z`: z varies fastest, as in
//! OpenVDB's `InternalNode::coordToOffset`. Masks are `u64` words, bit `n` in
//! word `n / 64`.

use super::value::VoxelValue;
use super::Coord;
use std::collections::BTreeMap;

/// Behaviour shared by leaves and internal nodes.
pub trait Node<T: VoxelValue>: Sized + Send + Sync {
    /// log2 of the node's side in voxels (3 for a leaf, 7, 12).
    const TOTAL_LOG2: u32;
    /// A node at `origin` (aligned to its size) whose every voxel holds `fill`.
    fn filled(origin: Coord, fill: T, active: bool) -> Self;
    /// The node's origin (its minimum corner).
    fn origin(&self) -> Coord;
    /// The value and active state at `ijk`, which lies inside the node.
    fn probe(&self, ijk: Coord) -> (T, bool);
    /// Sets the value and state at `ijk`, which lies inside the node.
    fn set(&mut self, ijk: Coord, value: T, active: bool);
    /// Number of active voxels, tiles counted by the voxels they cover.
    fn active_count(&self) -> u64;
    /// Calls `f(min corner, side, value)` for every active leaf voxel
    /// (side 1) and active tile (side = tile size), in tree order.
    fn for_each_active(&self, f: &mut dyn FnMut(Coord, u32, T));
    /// Number of leaves below (1 for a leaf).
    fn leaf_count(&self) -> usize;
}

#[inline]
fn bit(mask: &[u64], n: usize) -> bool {
    mask[n >> 6] & (1u64 << (n & 63)) != 0
}

#[inline]
fn set_bit(mask: &mut [u64], n: usize, on: bool) {
    if on {
        mask[n >> 6] |= 1u64 << (n & 63);
    } else {
        mask[n >> 6] &= !(1u64 << (n & 63));
    }
}

/// Index of the local cell holding `ijk` in a node of `log2` cells a side,
/// each cell `2^child_log2` voxels.
#[inline]
fn cell_index(ijk: Coord, log2: u32, child_log2: u32) -> usize {
    let m = (1i32 << log2) - 1;
    let x = ((ijk[0] >> child_log2) & m) as usize;
    let y = ((ijk[1] >> child_log2) & m) as usize;
    let z = ((ijk[2] >> child_log2) & m) as usize;
    (x << (2 * log2)) | (y << log2) | z
}

/// The minimum corner of local cell `n` of a node at `origin`.
#[inline]
pub fn cell_origin(origin: Coord, n: usize, log2: u32, child_log2: u32) -> Coord {
    let m = (1usize << log2) - 1;
    let x = (n >> (2 * log2)) & m;
    let y = (n >> log2) & m;
    let z = n & m;
    [
        origin[0] + ((x as i32) << child_log2),
        origin[1] + ((y as i32) << child_log2),
        origin[2] + ((z as i32) << child_log2),
    ]
}

/// An 8³ leaf: 512 values and an active mask of 8 words.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf<T> {
    pub(crate) origin: Coord,
    pub(crate) value_mask: [u64; 8],
    /// 512 values, index `(x << 6) | (y << 3) | z`.
    pub(crate) values: Vec<T>,
}

impl<T: VoxelValue> Leaf<T> {
    pub const LOG2: u32 = 3;
    pub const SIZE: usize = 512;
    /// A leaf at `origin` with every voxel inactive at `fill`.
    pub fn new(origin: Coord, fill: T) -> Self {
        Leaf {
            origin,
            value_mask: [0; 8],
            values: vec![fill; Self::SIZE],
        }
    }
    /// Sets voxel `n` to `value` and makes it active.
    pub fn set_on(&mut self, n: usize, value: T) {
        self.values[n] = value;
        set_bit(&mut self.value_mask, n, true);
    }
    /// The index coordinates of voxel `n`.
    pub fn coord(&self, n: usize) -> Coord {
        cell_origin(self.origin, n, Self::LOG2, 0)
    }
    /// Every active voxel as (index coordinates, value), in voxel order.
    pub fn active(&self) -> impl Iterator<Item = (Coord, T)> + '_ {
        (0..Self::SIZE)
            .filter(|&n| self.is_on(n))
            .map(|n| (self.coord(n), self.values[n]))
    }
    /// Number of active voxels.
    pub fn active_voxels(&self) -> u32 {
        self.value_mask.iter().map(|w| w.count_ones()).sum()
    }
    /// Is voxel `n` active?
    pub fn is_on(&self, n: usize) -> bool {
        bit(&self.value_mask, n)
    }
}

impl<T: VoxelValue> Node<T> for Leaf<T> {
    const TOTAL_LOG2: u32 = 3;
    fn filled(origin: Coord, fill: T, active: bool) -> Self {
        Leaf {
            origin,
            value_mask: if active { [u64::MAX; 8] } else { [0; 8] },
            values: vec![fill; 512],
        }
    }
    fn origin(&self) -> Coord {
        self.origin
    }
    fn probe(&self, ijk: Coord) -> (T, bool) {
        let n = cell_index(ijk, 3, 0);
        (self.values[n], bit(&self.value_mask, n))
    }
    fn set(&mut self, ijk: Coord, value: T, active: bool) {
        let n = cell_index(ijk, 3, 0);
        self.values[n] = value;
        set_bit(&mut self.value_mask, n, active);
    }
    fn active_count(&self) -> u64 {
        self.active_voxels() as u64
    }
    fn for_each_active(&self, f: &mut dyn FnMut(Coord, u32, T)) {
        for (w, &word) in self.value_mask.iter().enumerate() {
            let mut word = word;
            while word != 0 {
                let n = w * 64 + word.trailing_zeros() as usize;
                word &= word - 1;
                f(cell_origin(self.origin, n, 3, 0), 1, self.values[n]);
            }
        }
    }
    fn leaf_count(&self) -> usize {
        1
    }
}

/// An internal node of `2^LOG2` children a side. Each slot holds either a
/// child (`child_mask` on) or a tile value (`tiles[n]`, active when
/// `value_mask` is on).
#[derive(Clone, Debug)]
pub struct Internal<C, T, const LOG2: u32> {
    pub(crate) origin: Coord,
    pub(crate) child_mask: Vec<u64>,
    pub(crate) value_mask: Vec<u64>,
    /// Tile values, one per slot; meaningless where a child is.
    pub(crate) tiles: Vec<T>,
    pub(crate) children: Vec<Option<Box<C>>>,
}

/// A 16³ internal node of leaves (128 voxels a side).
pub type Lower<T> = Internal<Leaf<T>, T, 4>;
/// A 32³ internal node of lower nodes (4096 voxels a side).
pub type Upper<T> = Internal<Lower<T>, T, 5>;

impl<C: Node<T>, T: VoxelValue, const LOG2: u32> Internal<C, T, LOG2> {
    /// Number of slots, `2^(3 LOG2)`.
    pub const NUM: usize = 1 << (3 * LOG2);
    /// Is slot `n` a child?
    pub fn is_child(&self, n: usize) -> bool {
        bit(&self.child_mask, n)
    }
    /// Is slot `n` an active tile (or, for a child slot, flagged active)?
    pub fn is_value_on(&self, n: usize) -> bool {
        bit(&self.value_mask, n)
    }
    /// Puts `child` in slot `n` (the child's origin must be that slot's).
    pub fn set_child(&mut self, n: usize, child: C) {
        self.children[n] = Some(Box::new(child));
        set_bit(&mut self.child_mask, n, true);
        set_bit(&mut self.value_mask, n, false);
    }
    /// Children in bit order, with their slot index.
    pub fn iter_children(&self) -> impl Iterator<Item = (usize, &C)> {
        self.children
            .iter()
            .enumerate()
            .filter_map(|(n, c)| c.as_deref().map(|c| (n, c)))
    }
    /// Mutable children in bit order.
    pub fn iter_children_mut(&mut self) -> impl Iterator<Item = &mut C> {
        self.children.iter_mut().filter_map(|c| c.as_deref_mut())
    }
    /// Sets slot `n` to a tile.
    pub fn set_tile(&mut self, n: usize, value: T, active: bool) {
        self.children[n] = None;
        set_bit(&mut self.child_mask, n, false);
        set_bit(&mut self.value_mask, n, active);
        self.tiles[n] = value;
    }
}

impl<C: Node<T>, T: VoxelValue, const LOG2: u32> Node<T> for Internal<C, T, LOG2> {
    const TOTAL_LOG2: u32 = LOG2 + C::TOTAL_LOG2;
    fn filled(origin: Coord, fill: T, active: bool) -> Self {
        let num = 1usize << (3 * LOG2);
        let words = num.div_ceil(64);
        let mut children = Vec::with_capacity(num);
        children.resize_with(num, || None);
        Internal {
            origin,
            child_mask: vec![0; words],
            value_mask: vec![if active { u64::MAX } else { 0 }; words],
            tiles: vec![fill; num],
            children,
        }
    }
    fn origin(&self) -> Coord {
        self.origin
    }
    fn probe(&self, ijk: Coord) -> (T, bool) {
        let n = cell_index(ijk, LOG2, C::TOTAL_LOG2);
        match &self.children[n] {
            Some(c) => c.probe(ijk),
            None => (self.tiles[n], bit(&self.value_mask, n)),
        }
    }
    fn set(&mut self, ijk: Coord, value: T, active: bool) {
        let n = cell_index(ijk, LOG2, C::TOTAL_LOG2);
        if self.children[n].is_none() {
            let (tile, on) = (self.tiles[n], bit(&self.value_mask, n));
            if tile == value && on == active {
                return;
            }
            let o = cell_origin(self.origin, n, LOG2, C::TOTAL_LOG2);
            self.set_child(n, C::filled(o, tile, on));
        }
        if let Some(c) = self.children[n].as_deref_mut() {
            c.set(ijk, value, active);
        }
    }
    fn active_count(&self) -> u64 {
        let tile_voxels = 1u64 << (3 * C::TOTAL_LOG2);
        let mut count = 0;
        for n in 0..Self::NUM {
            match &self.children[n] {
                Some(c) => count += c.active_count(),
                None if bit(&self.value_mask, n) => count += tile_voxels,
                None => {}
            }
        }
        count
    }
    fn for_each_active(&self, f: &mut dyn FnMut(Coord, u32, T)) {
        for n in 0..Self::NUM {
            match &self.children[n] {
                Some(c) => c.for_each_active(f),
                None if bit(&self.value_mask, n) => f(
                    cell_origin(self.origin, n, LOG2, C::TOTAL_LOG2),
                    1 << C::TOTAL_LOG2,
                    self.tiles[n],
                ),
                None => {}
            }
        }
    }
    fn leaf_count(&self) -> usize {
        self.iter_children().map(|(_, c)| c.leaf_count()).sum()
    }
}

/// An entry of the root map: a 32³ node or a tile covering 4096³ voxels.
#[derive(Clone, Debug)]
pub enum RootEntry<T> {
    Child(Box<Upper<T>>),
    Tile { value: T, active: bool },
}

/// The whole tree: a background value (returned where nothing is stored) and
/// a root map keyed by 4096-aligned origin, sorted by signed (x, y, z) as
/// OpenVDB's `RootNode` map is.
#[derive(Clone, Debug)]
pub struct Tree<T> {
    pub(crate) background: T,
    pub(crate) root: BTreeMap<Coord, RootEntry<T>>,
}

/// The root key (4096-aligned origin) of the upper node holding `ijk`.
pub fn root_key(ijk: Coord) -> Coord {
    let m = !((1i32 << 12) - 1);
    [ijk[0] & m, ijk[1] & m, ijk[2] & m]
}

impl<T: VoxelValue> Tree<T> {
    /// An empty tree.
    pub fn new(background: T) -> Self {
        Tree {
            background,
            root: BTreeMap::new(),
        }
    }

    /// The value at `ijk` (background where nothing is stored).
    pub fn get(&self, ijk: Coord) -> T {
        self.probe(ijk).0
    }

    /// The value and active state at `ijk`.
    pub fn probe(&self, ijk: Coord) -> (T, bool) {
        match self.root.get(&root_key(ijk)) {
            Some(RootEntry::Child(u)) => u.probe(ijk),
            Some(RootEntry::Tile { value, active }) => (*value, *active),
            None => (self.background, false),
        }
    }

    /// The leaf holding `ijk`, or the value of the tile (or the background)
    /// that covers it: one descent for a whole leaf's values.
    pub fn leaf_or_value(&self, ijk: Coord) -> Result<&Leaf<T>, T> {
        match self.root.get(&root_key(ijk)) {
            Some(RootEntry::Child(u)) => {
                let n = cell_index(ijk, 5, <Lower<T> as Node<T>>::TOTAL_LOG2);
                match &u.children[n] {
                    Some(l) => {
                        let m = cell_index(ijk, 4, <Leaf<T> as Node<T>>::TOTAL_LOG2);
                        match &l.children[m] {
                            Some(leaf) => Ok(leaf),
                            None => Err(l.tiles[m]),
                        }
                    }
                    None => Err(u.tiles[n]),
                }
            }
            Some(RootEntry::Tile { value, .. }) => Err(*value),
            None => Err(self.background),
        }
    }

    /// Sets the value at `ijk` and marks it active.
    pub fn set(&mut self, ijk: Coord, value: T) {
        self.set_value(ijk, value, true);
    }

    /// Sets the value and active state at `ijk`, creating nodes as needed.
    pub fn set_value(&mut self, ijk: Coord, value: T, active: bool) {
        let key = root_key(ijk);
        let bg = self.background;
        let entry = self.root.entry(key).or_insert(RootEntry::Tile {
            value: bg,
            active: false,
        });
        if let RootEntry::Tile {
            value: tv,
            active: ta,
        } = *entry
        {
            if tv == value && ta == active {
                return;
            }
            *entry = RootEntry::Child(Box::new(Upper::filled(key, tv, ta)));
        }
        if let RootEntry::Child(u) = entry {
            u.set(ijk, value, active);
        }
    }

    /// Upper nodes in root order.
    pub fn uppers(&self) -> impl Iterator<Item = &Upper<T>> {
        self.root.values().filter_map(|e| match e {
            RootEntry::Child(u) => Some(&**u),
            RootEntry::Tile { .. } => None,
        })
    }

    /// Every leaf, in file order (root order, then bit order).
    pub fn leaves(&self) -> Vec<&Leaf<T>> {
        let mut out = Vec::new();
        for u in self.uppers() {
            for (_, l) in u.iter_children() {
                for (_, leaf) in l.iter_children() {
                    out.push(leaf);
                }
            }
        }
        out
    }

    /// Number of leaves.
    pub fn leaf_count(&self) -> usize {
        self.uppers().map(|u| u.leaf_count()).sum()
    }

    /// Number of active voxels, active tiles counted by the voxels they cover.
    pub fn active_voxel_count(&self) -> u64 {
        self.root
            .values()
            .map(|e| match e {
                RootEntry::Child(u) => u.active_count(),
                RootEntry::Tile { active: true, .. } => 1u64 << 36,
                RootEntry::Tile { .. } => 0,
            })
            .sum()
    }

    /// Active voxel count and inclusive index bounds (`None` when empty),
    /// without visiting voxels one by one: leaves are bounded from their
    /// mask words (word x holds row x; byte y of a word holds row y).
    pub fn active_bbox(&self) -> (u64, Option<(Coord, Coord)>) {
        // (count, lo, hi)
        let mut acc = (0u64, [i32::MAX; 3], [i32::MIN; 3]);
        fn grow(acc: &mut (u64, Coord, Coord), n: u64, a: Coord, b: Coord) {
            acc.0 += n;
            for i in 0..3 {
                acc.1[i] = acc.1[i].min(a[i]);
                acc.2[i] = acc.2[i].max(b[i]);
            }
        }
        fn visit_tile(acc: &mut (u64, Coord, Coord), o: Coord, side: u32) {
            let s = side as i32 - 1;
            grow(acc, (side as u64).pow(3), o, [o[0] + s, o[1] + s, o[2] + s]);
        }
        for (key, e) in &self.root {
            let u = match e {
                RootEntry::Child(u) => u,
                RootEntry::Tile { active: true, .. } => {
                    visit_tile(&mut acc, *key, 4096);
                    continue;
                }
                RootEntry::Tile { .. } => continue,
            };
            for n in 0..Upper::<T>::NUM {
                if !u.is_child(n) && u.is_value_on(n) {
                    visit_tile(&mut acc, cell_origin(u.origin, n, 5, 7), 128);
                }
            }
            for (_, l) in u.iter_children() {
                for n in 0..Lower::<T>::NUM {
                    if !l.is_child(n) && l.is_value_on(n) {
                        visit_tile(&mut acc, cell_origin(l.origin, n, 4, 3), 8);
                    }
                }
                for (_, leaf) in l.iter_children() {
                    let m = &leaf.value_mask;
                    let any = m.iter().fold(0u64, |a, w| a | w);
                    if any == 0 {
                        continue;
                    }
                    let mut xs = (0..8).filter(|&x| m[x] != 0);
                    let x0 = xs.clone().next().unwrap_or(0) as i32;
                    let x1 = xs.next_back().unwrap_or(0) as i32;
                    let mut ys = (0..8).filter(|&y| (any >> (8 * y)) & 0xff != 0);
                    let y0 = ys.clone().next().unwrap_or(0);
                    let y1 = ys.next_back().unwrap_or(0);
                    let zb = (0..8).fold(0u64, |a, y| a | ((any >> (8 * y)) & 0xff));
                    let z0 = zb.trailing_zeros() as i32;
                    let z1 = 63 - zb.leading_zeros() as i32;
                    let o = leaf.origin;
                    grow(
                        &mut acc,
                        leaf.active_voxels() as u64,
                        [o[0] + x0, o[1] + y0, o[2] + z0],
                        [o[0] + x1, o[1] + y1, o[2] + z1],
                    );
                }
            }
        }
        (acc.0, (acc.0 > 0).then_some((acc.1, acc.2)))
    }

    /// Calls `f(min corner, side, value)` for every active voxel (side 1) and
    /// active tile (side 8^k), in tree order.
    pub fn for_each_active(&self, mut f: impl FnMut(Coord, u32, T)) {
        for (key, e) in &self.root {
            match e {
                RootEntry::Child(u) => u.for_each_active(&mut f),
                RootEntry::Tile {
                    value,
                    active: true,
                } => f(*key, 4096, *value),
                RootEntry::Tile { .. } => {}
            }
        }
    }

    /// Every active voxel with its value, tiles expanded voxel by voxel.
    /// Meant for small grids and tests: an active root tile has 2^36 voxels.
    pub fn active_voxels(&self) -> Vec<(Coord, T)> {
        let mut out = Vec::new();
        self.for_each_active(|o, side, v| {
            let s = side as i32;
            for i in 0..s {
                for j in 0..s {
                    for k in 0..s {
                        out.push(([o[0] + i, o[1] + j, o[2] + k], v));
                    }
                }
            }
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn insert_and_lookup_across_nodes_and_signs() {
        let mut t = Tree::new(0.5f32);
        let pts: [Coord; 6] = [
            [0, 0, 0],
            [-1, -1, -1],
            [7, 8, 9],
            [4095, -4096, 4096],
            [-100000, 3, 77],
            [127, 128, -129],
        ];
        for (i, p) in pts.iter().enumerate() {
            t.set(*p, i as f32);
        }
        for (i, p) in pts.iter().enumerate() {
            assert_eq!(t.probe(*p), (i as f32, true), "{p:?}");
        }
        assert_eq!(t.probe([1, 0, 0]), (0.5, false));
        assert_eq!(t.get([1 << 20, 0, 0]), 0.5);
        assert_eq!(t.active_voxel_count(), 6);
        // Each point is in its own leaf except none share: 6 leaves.
        assert_eq!(t.leaf_count(), 6);
        // Root keys are 4096-aligned and sorted by signed x, then y, then z.
        let keys: Vec<Coord> = t.root.keys().copied().collect();
        let mut sorted = keys.clone();
        sorted.sort();
        assert_eq!(keys, sorted);
        assert_eq!(keys[0], [-102400, 0, 0]);
        assert!(keys.contains(&[0, -4096, 4096]));
    }

    #[test]
    fn bit_order_has_z_fastest() {
        assert_eq!(cell_index([0, 0, 1], 3, 0), 1);
        assert_eq!(cell_index([0, 1, 0], 3, 0), 8);
        assert_eq!(cell_index([1, 0, 0], 3, 0), 64);
        assert_eq!(cell_index([-1, -1, -1], 3, 0), 511);
        assert_eq!(cell_index([8, 0, 16], 4, 3), (1 << 8) | 2);
        assert_eq!(cell_origin([-128, 0, 0], (1 << 8) | 2, 4, 3), [-120, 0, 16]);
    }

    #[test]
    fn iteration_visits_active_voxels_in_order_once() {
        let mut t = Tree::new(0.0f32);
        t.set([3, 2, 1], 1.0);
        t.set([-3, 2, 1], 2.0);
        t.set([3, 2, 2], 3.0);
        t.set_value([5, 5, 5], 9.0, false);
        let v = t.active_voxels();
        assert_eq!(
            v,
            vec![([-3, 2, 1], 2.0), ([3, 2, 1], 1.0), ([3, 2, 2], 3.0)]
        );
        assert_eq!(t.probe([5, 5, 5]), (9.0, false));
    }

    #[test]
    fn fast_bbox_agrees_with_voxel_walk() {
        let mut t = Tree::new(0.0f32);
        for (i, p) in [
            [3, 9, -2],
            [-40, 7, 7],
            [100, -300, 5],
            [8, 8, 8],
            [15, 0, 1],
        ]
        .iter()
        .enumerate()
        {
            t.set(*p, i as f32);
        }
        let s = crate::volume::Stats::of(&t);
        assert_eq!(t.active_bbox(), (s.active_voxels, s.bbox));
        assert_eq!(t.active_bbox().1, Some(([-40, -300, -2], [100, 9, 8])));
    }

    #[test]
    fn tiles_count_and_split_on_write() {
        let mut t = Tree::new(0.0f32);
        t.set([0, 0, 0], 1.0);
        let RootEntry::Child(u) = t.root.get_mut(&[0, 0, 0]).unwrap() else {
            panic!("expected an upper node");
        };
        // Make slot 1 of the upper node (z in 128..256) an active tile of 2.0.
        u.set_tile(1, 2.0, true);
        assert_eq!(t.active_voxel_count(), 1 + 128 * 128 * 128);
        assert_eq!(t.probe([5, 6, 200]), (2.0, true));
        // Writing into the tile splits it and keeps its other voxels.
        t.set([5, 6, 200], 7.0);
        assert_eq!(t.probe([5, 6, 200]), (7.0, true));
        assert_eq!(t.probe([5, 6, 201]), (2.0, true));
        assert_eq!(t.active_voxel_count(), 1 + 128 * 128 * 128);
    }
}
