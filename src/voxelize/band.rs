//! The narrow band itself: 8³ leaves of exact distances, their signs, and
//! the optional interior fill. Index space throughout (voxel units), with
//! values written in meters.

use super::pseudo_normal::PseudoNormals;
use super::SignStats;
use crate::mesh::bvh::Bvh;
use crate::mesh::closest::closest_on_triangle;
use crate::mesh::WindingNumber;
use glam::{DVec3, IVec3};
use rayon::prelude::*;

/// Voxels along a leaf edge (OpenVDB's leaf level: 2³ = 8).
pub const LEAF_DIM: i32 = 8;
pub const LEAF_VOXELS: usize = 512;

/// One 8³ block of voxels with values and an active mask. Voxel n is at
/// origin + (n >> 6, (n >> 3) & 7, n & 7), OpenVDB's leaf order.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf {
    pub origin: [i32; 3],
    pub values: Box<[f32; LEAF_VOXELS]>,
    pub mask: [u64; 8],
}

impl Leaf {
    pub fn new(origin: [i32; 3], fill: f32) -> Self {
        Leaf {
            origin,
            values: Box::new([fill; LEAF_VOXELS]),
            mask: [0; 8],
        }
    }

    pub fn is_active(&self, n: usize) -> bool {
        self.mask[n >> 6] >> (n & 63) & 1 == 1
    }

    pub fn set(&mut self, n: usize, value: f32) {
        self.values[n] = value;
        self.mask[n >> 6] |= 1 << (n & 63);
    }

    pub fn active_count(&self) -> u32 {
        self.mask.iter().map(|m| m.count_ones()).sum()
    }

    pub fn coord(&self, n: usize) -> [i32; 3] {
        let o = self.origin;
        [
            o[0] + (n >> 6) as i32,
            o[1] + ((n >> 3) & 7) as i32,
            o[2] + (n & 7) as i32,
        ]
    }

    pub fn active(&self) -> impl Iterator<Item = ([i32; 3], f32)> + '_ {
        (0..LEAF_VOXELS)
            .filter(|&n| self.is_active(n))
            .map(|n| (self.coord(n), self.values[n]))
    }
}

fn leaf_key(i: IVec3) -> IVec3 {
    IVec3::new(
        i.x.div_euclid(LEAF_DIM),
        i.y.div_euclid(LEAF_DIM),
        i.z.div_euclid(LEAF_DIM),
    )
}

/// Voxel index range (inclusive) within `w` of a triangle's bounds.
fn voxel_range(t: &[DVec3; 3], w: f64) -> (IVec3, IVec3) {
    let lo = t[0].min(t[1]).min(t[2]) - DVec3::splat(w);
    let hi = t[0].max(t[1]).max(t[2]) + DVec3::splat(w);
    (lo.ceil().as_ivec3(), hi.floor().as_ivec3())
}

/// Every leaf within reach of a triangle, with the triangles that reach it in
/// ascending order. Sorted by leaf key, so the result does not depend on the
/// thread count.
fn bin(tris: &[[DVec3; 3]], w: f64) -> Vec<(IVec3, Vec<u32>)> {
    let mut pairs: Vec<([i32; 3], u32)> = tris
        .par_iter()
        .enumerate()
        .flat_map_iter(|(ti, t)| {
            let (lo, hi) = voxel_range(t, w);
            let (klo, khi) = (leaf_key(lo), leaf_key(hi));
            let mut v = Vec::new();
            for x in klo.x..=khi.x {
                for y in klo.y..=khi.y {
                    for z in klo.z..=khi.z {
                        v.push(([x, y, z], ti as u32));
                    }
                }
            }
            v
        })
        .collect();
    pairs.par_sort_unstable();
    let mut out: Vec<(IVec3, Vec<u32>)> = Vec::new();
    for (k, t) in pairs {
        let key = IVec3::from_array(k);
        match out.last_mut() {
            Some((last, list)) if *last == key => list.push(t),
            _ => out.push((key, vec![t])),
        }
    }
    out
}

/// Distances and signs of every narrow-band leaf. Values are meters
/// (`voxel_size` times the index-space distance), negative inside.
pub fn signed_band(
    tris: &[[DVec3; 3]],
    indices: &[[u32; 3]],
    w: f64,
    voxel_size: f64,
    normals: &PseudoNormals,
    winding: &WindingNumber,
) -> (Vec<Leaf>, SignStats) {
    let bins = bin(tris, w);
    let results: Vec<(Option<Leaf>, SignStats)> = bins
        .par_iter()
        .map(|(key, list)| leaf_band(*key, list, tris, indices, w, voxel_size, normals, winding))
        .collect();
    let mut stats = SignStats::default();
    let mut leaves = Vec::with_capacity(results.len());
    for (leaf, s) in results {
        stats.by_pseudo_normal += s.by_pseudo_normal;
        stats.by_winding_number += s.by_winding_number;
        stats.leaves_rechecked += s.leaves_rechecked;
        leaves.extend(leaf);
    }
    (leaves, stats)
}

#[allow(clippy::too_many_arguments)]
fn leaf_band(
    key: IVec3,
    list: &[u32],
    tris: &[[DVec3; 3]],
    indices: &[[u32; 3]],
    w: f64,
    voxel_size: f64,
    normals: &PseudoNormals,
    winding: &WindingNumber,
) -> (Option<Leaf>, SignStats) {
    let origin = key * LEAF_DIM;
    let w2 = w * w;
    let mut dist2 = [f64::INFINITY; LEAF_VOXELS];
    let mut best = [u32::MAX; LEAF_VOXELS];
    for &ti in list {
        let t = &tris[ti as usize];
        let (lo, hi) = voxel_range(t, w);
        let lo = lo.max(origin);
        let hi = hi.min(origin + IVec3::splat(LEAF_DIM - 1));
        let n = (t[1] - t[0]).cross(t[2] - t[0]);
        let n_len = n.length();
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                for z in lo.z..=hi.z {
                    let p = DVec3::new(x as f64, y as f64, z as f64);
                    // The distance to the plane bounds the distance below.
                    if n_len > 0.0 {
                        let h = (p - t[0]).dot(n) / n_len;
                        if h * h >= w2 {
                            continue;
                        }
                    }
                    let idx =
                        (((x - origin.x) << 6) | ((y - origin.y) << 3) | (z - origin.z)) as usize;
                    let c = closest_on_triangle(p, t[0], t[1], t[2]);
                    let d2 = c.point.distance_squared(p);
                    // Triangles come in ascending order: strict < keeps the
                    // lowest index on ties.
                    if d2 < dist2[idx] && d2 < w2 {
                        dist2[idx] = d2;
                        best[idx] = ti;
                    }
                }
            }
        }
    }
    let mut stats = SignStats::default();
    // Local signs from pseudo-normals; None where the winding number must decide.
    let mut local: [Option<bool>; LEAF_VOXELS] = [None; LEAF_VOXELS];
    // Per octant (4³ sub-block) and local sign, the voxel farthest from the
    // surface: where the winding number is checked.
    let mut deepest: [[Option<(f64, usize)>; 2]; 8] = [[None; 2]; 8];
    let pos = |n: usize| {
        DVec3::new(
            (origin.x + (n >> 6) as i32) as f64,
            (origin.y + ((n >> 3) & 7) as i32) as f64,
            (origin.z + (n & 7) as i32) as f64,
        )
    };
    let mut any = false;
    for n in 0..LEAF_VOXELS {
        let ti = best[n];
        if ti == u32::MAX {
            continue;
        }
        any = true;
        let p = pos(n);
        let t = &tris[ti as usize];
        let c = closest_on_triangle(p, t[0], t[1], t[2]);
        let offset = p - c.point;
        let inside = normals
            .at(ti, &indices[ti as usize], c.feature)
            .and_then(|nrm| {
                let s = offset.dot(nrm);
                (s.abs() > 1e-9 * offset.length().max(1e-300)).then_some(s < 0.0)
            });
        local[n] = inside;
        if let Some(side) = inside {
            let octant = ((n >> 8) & 1) << 2 | ((n >> 5) & 1) << 1 | ((n >> 2) & 1);
            let slot = &mut deepest[octant][side as usize];
            if slot.is_none_or(|(bd, _)| dist2[n] > bd) {
                *slot = Some((dist2[n], n));
            }
        }
    }
    if !any {
        return (None, stats);
    }
    let consistent = deepest.iter().all(|sides| {
        sides[0].is_none_or(|(_, n)| winding.at(pos(n)) <= 0.5)
            && sides[1].is_none_or(|(_, n)| winding.at(pos(n)) > 0.5)
    });
    if !consistent {
        stats.leaves_rechecked = 1;
    }
    let mut leaf = Leaf::new(origin.to_array(), (w * voxel_size) as f32);
    for n in 0..LEAF_VOXELS {
        if best[n] == u32::MAX {
            continue;
        }
        let inside = match (consistent, local[n]) {
            (true, Some(s)) => {
                stats.by_pseudo_normal += 1;
                s
            }
            _ => {
                stats.by_winding_number += 1;
                winding.at(pos(n)) > 0.5
            }
        };
        let d = dist2[n].sqrt() * voxel_size;
        leaf.set(n, if inside { -d as f32 } else { d as f32 });
    }
    (Some(leaf), stats)
}

/// Activates every voxel inside the mesh that the band did not reach, with
/// its exact distance (negative). Leaves inside the bounds but away from the
/// band are classified by the winding number at their centre, voxel by voxel
/// where the centre's value is within 0.25 of the threshold.
pub fn fill_interior(
    leaves: &mut Vec<Leaf>,
    bvh: &Bvh,
    winding: &WindingNumber,
    w: f64,
    voxel_size: f64,
) {
    let Some(root) = bvh.nodes.first() else {
        return;
    };
    // Band leaves reach w voxels past the mesh bounds.
    let reach = DVec3::splat(w + 1.0);
    let (klo, khi) = (
        leaf_key((root.lo - reach).floor().as_ivec3()),
        leaf_key((root.hi + reach).ceil().as_ivec3()),
    );
    let bg = (w * voxel_size) as f32;
    let existing: std::collections::HashMap<[i32; 3], usize> = leaves
        .iter()
        .enumerate()
        .map(|(i, l)| (l.origin, i))
        .collect();
    let mut keys = Vec::new();
    for x in klo.x..=khi.x {
        for y in klo.y..=khi.y {
            for z in klo.z..=khi.z {
                keys.push(IVec3::new(x, y, z) * LEAF_DIM);
            }
        }
    }
    let fill_voxel = |p: DVec3| -> Option<f32> {
        (winding.at(p) > 0.5).then(|| {
            bvh.closest(p)
                .map(|h| -(h.distance * voxel_size) as f32)
                .unwrap_or(-bg)
        })
    };
    let new_leaves: Vec<(usize, Leaf)> = keys
        .par_iter()
        .enumerate()
        .filter_map(|(order, origin)| {
            let pos = |n: usize| {
                DVec3::new(
                    (origin.x + (n >> 6) as i32) as f64,
                    (origin.y + ((n >> 3) & 7) as i32) as f64,
                    (origin.z + (n & 7) as i32) as f64,
                )
            };
            let mut leaf = match existing.get(&origin.to_array()) {
                Some(&i) => leaves[i].clone(),
                None => {
                    let centre = origin.as_dvec3() + DVec3::splat(3.5);
                    let wc = winding.at(centre);
                    if wc < 0.25 {
                        return None;
                    }
                    let mut leaf = Leaf::new(origin.to_array(), bg);
                    if wc > 0.75 {
                        for n in 0..LEAF_VOXELS {
                            let d = bvh
                                .closest(pos(n))
                                .map(|h| h.distance * voxel_size)
                                .unwrap_or(w * voxel_size);
                            leaf.set(n, -d as f32);
                        }
                        return Some((order, leaf));
                    }
                    leaf
                }
            };
            let mut changed = false;
            for n in 0..LEAF_VOXELS {
                if !leaf.is_active(n) {
                    if let Some(v) = fill_voxel(pos(n)) {
                        leaf.set(n, v);
                        changed = true;
                    }
                }
            }
            (changed || existing.contains_key(&origin.to_array())).then_some((order, leaf))
        })
        .collect();
    *leaves = new_leaves.into_iter().map(|(_, l)| l).collect();
}
