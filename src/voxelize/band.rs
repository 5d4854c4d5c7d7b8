//! The narrow band itself: 8³ leaves of exact distances, their signs, and
//! the optional interior fill. Index space throughout (voxel units), with
//! values written in meters.

use super::pseudo_normal::PseudoNormals;
use super::sign_check::SignCheck;
use super::SignStats;
use crate::mesh::bvh::Bvh;
use crate::mesh::closest::closest_on_triangle;
use crate::mesh::closest::Feature;
use crate::mesh::WindingNumber;
use glam::{DVec3, IVec3};
use rayon::prelude::*;

/// Voxels along a leaf edge (OpenVDB's leaf level: 2³ = 8).
pub const LEAF_DIM: i32 = 1 << Leaf::LOG2;
pub const LEAF_VOXELS: usize = Leaf::SIZE;

/// The band's 8³ blocks are the volume tree's leaves, so the grid takes them
/// as they are.
pub type Leaf = crate::volume::Leaf<f32>;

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
pub fn bin(tris: &[[DVec3; 3]], w: f64) -> Vec<(IVec3, Vec<u32>)> {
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
pub fn signed_band(bins: &[(IVec3, Vec<u32>)], ctx: &Band) -> (Vec<Leaf>, SignStats) {
    let results: Vec<(Option<Leaf>, SignStats)> = bins
        .par_iter()
        .map(|(key, list)| leaf_band(*key, list, ctx))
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

/// What every leaf of the band is computed from.
pub struct Band<'a> {
    /// The mesh's triangles, in index space, and their vertex indices.
    pub(crate) tris: &'a [[DVec3; 3]],
    pub(crate) indices: &'a [[u32; 3]],
    /// Half-width of the band, voxels.
    pub(crate) w: f64,
    /// Voxel edge, m.
    pub(crate) voxel_size: f64,
    pub(crate) normals: &'a PseudoNormals,
    pub(crate) winding: &'a WindingNumber<'a>,
    /// Where the pseudo-normal sign may be wrong.
    pub(crate) sign_check: &'a SignCheck,
}

/// The narrow-band leaf at `key` (leaf coordinates) from the triangles
/// `list` binned to it: exact distances, signed by the pseudo-normals where
/// they agree with the winding number and by the winding number elsewhere.
fn leaf_band(key: IVec3, list: &[u32], ctx: &Band) -> (Option<Leaf>, SignStats) {
    let w = ctx.w;
    let origin = key * LEAF_DIM;
    let Closest {
        dist2,
        best,
        feature,
        offset,
    } = closest_in_leaf(origin, list, ctx);
    let pos = |n: usize| {
        DVec3::new(
            (origin.x + (n >> 6) as i32) as f64,
            (origin.y + ((n >> 3) & 7) as i32) as f64,
            (origin.z + (n & 7) as i32) as f64,
        )
    };
    let doubtful = ctx
        .sign_check
        .needs_winding(origin.as_dvec3() + DVec3::splat(3.5), list);
    let mut stats = SignStats::default();
    // Local signs from pseudo-normals; None where the winding number must
    // decide. Per octant (one octant for the whole leaf when not doubtful) and
    // local sign, the voxel farthest from the surface: where the winding
    // number checks the local sign.
    let mut local: [Option<bool>; LEAF_VOXELS] = [None; LEAF_VOXELS];
    let mut deepest: [[Option<(f64, usize)>; 2]; 8] = [[None; 2]; 8];
    let mut any = false;
    for n in 0..LEAF_VOXELS {
        let ti = best[n];
        if ti == u32::MAX {
            continue;
        }
        any = true;
        let off = offset[n];
        let inside = ctx
            .normals
            .at(ti, &ctx.indices[ti as usize], feature[n])
            .and_then(|nrm| {
                let s = off.dot(nrm);
                (s.abs() > 1e-9 * off.length().max(1e-300)).then_some(s < 0.0)
            });
        local[n] = inside;
        if let Some(side) = inside {
            let octant = if doubtful {
                ((n >> 8) & 1) << 2 | ((n >> 5) & 1) << 1 | ((n >> 2) & 1)
            } else {
                0
            };
            let slot = &mut deepest[octant][side as usize];
            if slot.is_none_or(|(bd, _)| dist2[n] > bd) {
                *slot = Some((dist2[n], n));
            }
        }
    }
    if !any {
        return (None, stats);
    }
    let winding = ctx.winding;
    let consistent = !doubtful
        || deepest.iter().all(|sides| {
            sides[0].is_none_or(|(_, n)| winding.at(pos(n)) <= 0.5)
                && sides[1].is_none_or(|(_, n)| winding.inside(pos(n)))
        });
    if !consistent {
        stats.leaves_rechecked = 1;
    }
    let mut leaf = Leaf::new(origin.to_array(), (w * ctx.voxel_size) as f32);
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
                winding.inside(pos(n))
            }
        };
        let d = dist2[n].sqrt() * ctx.voxel_size;
        leaf.set_on(n, if inside { -d as f32 } else { d as f32 });
    }
    flood_fill_signs(&mut leaf, (w * ctx.voxel_size) as f32);
    (Some(leaf), stats)
}

/// Per voxel of a leaf: the squared distance (voxels²) to the nearest
/// triangle within the band, that triangle (`u32::MAX`: none), the feature
/// of it that is closest and the offset from the closest point.
struct Closest {
    dist2: [f64; LEAF_VOXELS],
    best: [u32; LEAF_VOXELS],
    feature: [Feature; LEAF_VOXELS],
    offset: [DVec3; LEAF_VOXELS],
}

/// [`Closest`] for the leaf at `origin` (voxels) over the triangles `list`.
fn closest_in_leaf(origin: IVec3, list: &[u32], ctx: &Band) -> Closest {
    let (tris, w) = (ctx.tris, ctx.w);
    let w2 = w * w;
    let mut dist2 = [f64::INFINITY; LEAF_VOXELS];
    let mut best = [u32::MAX; LEAF_VOXELS];
    let mut feature = [Feature::Face; LEAF_VOXELS];
    let mut offset = [DVec3::ZERO; LEAF_VOXELS];
    for &ti in list {
        let t = &tris[ti as usize];
        let (lo, hi) = voxel_range(t, w);
        let lo = lo.max(origin);
        let hi = hi.min(origin + IVec3::splat(LEAF_DIM - 1));
        let n = (t[1] - t[0]).cross(t[2] - t[0]);
        let n_len = n.length();
        let nh = if n_len > 0.0 { n / n_len } else { DVec3::ZERO };
        // Bounding sphere of the triangle: a voxel farther than w from it
        // cannot be within w of the triangle.
        let centre = (t[0] + t[1] + t[2]) / 3.0;
        let radius = t.iter().map(|v| v.distance(centre)).fold(0.0, f64::max);
        let reach2 = (radius + w) * (radius + w);
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                // The distance to the plane bounds the distance from below:
                // only z with |h0 + z nz| < w can be in the band.
                let (mut z0, mut z1) = (lo.z, hi.z);
                if n_len > 0.0 {
                    let h0 = (DVec3::new(x as f64, y as f64, 0.0) - t[0]).dot(nh);
                    if nh.z.abs() > 1e-12 {
                        let (a, b) = ((-w - h0) / nh.z, (w - h0) / nh.z);
                        let (a, b) = (a.min(b), a.max(b));
                        z0 = z0.max(a.floor() as i32);
                        z1 = z1.min(b.ceil() as i32);
                    } else if h0.abs() >= w {
                        continue;
                    }
                }
                for z in z0..=z1 {
                    let p = DVec3::new(x as f64, y as f64, z as f64);
                    if p.distance_squared(centre) >= reach2 {
                        continue;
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
                        feature[idx] = c.feature;
                        offset[idx] = p - c.point;
                    }
                }
            }
        }
    }
    Closest {
        dist2,
        best,
        feature,
        offset,
    }
}

/// Gives every inactive voxel of a band leaf the value ±background with the
/// sign of the nearest active voxel, found line by line: along z within its
/// line, else from the nearest line (in y) of its x-plane that has one, else
/// from the nearest such plane (in x). Inactive voxels are at least a
/// half-width from the surface, so no surface lies between them and the
/// voxel they copy; OpenVDB's `signedFloodFill` gives the same result.
// The loops index `sign` and the leaf's voxels by the same (x, y, z).
#[allow(clippy::needless_range_loop)]
pub fn flood_fill_signs(leaf: &mut Leaf, background: f32) {
    let idx = |x: usize, y: usize, z: usize| (x << 6) | (y << 3) | z;
    // sign[x][y][z]: Some(negative) once known.
    let mut sign = [[[None::<bool>; 8]; 8]; 8];
    for x in 0..8 {
        for y in 0..8 {
            let actives: Vec<(usize, bool)> = (0..8)
                .filter(|&z| leaf.is_on(idx(x, y, z)))
                .map(|z| (z, leaf.values[idx(x, y, z)] < 0.0))
                .collect();
            if actives.is_empty() {
                continue;
            }
            for z in 0..8 {
                let nearest = actives
                    .iter()
                    .min_by_key(|(az, _)| (*az as i32 - z as i32).abs())
                    .map(|a| a.1);
                sign[x][y][z] = nearest;
            }
        }
        for y in 0..8 {
            if sign[x][y][0].is_some() {
                continue;
            }
            if let Some(src) = (0..8)
                .filter(|&yy| sign[x][yy][0].is_some())
                .min_by_key(|&yy| (yy as i32 - y as i32).abs())
            {
                sign[x][y] = sign[x][src];
            }
        }
    }
    for x in 0..8 {
        if sign[x][0][0].is_some() {
            continue;
        }
        if let Some(src) = (0..8)
            .filter(|&xx| sign[xx][0][0].is_some())
            .min_by_key(|&xx| (xx as i32 - x as i32).abs())
        {
            sign[x] = sign[src];
        }
    }
    for x in 0..8 {
        for y in 0..8 {
            for z in 0..8 {
                let n = idx(x, y, z);
                if !leaf.is_on(n) {
                    leaf.values[n] = if sign[x][y][z] == Some(true) {
                        -background
                    } else {
                        background
                    };
                }
            }
        }
    }
}

/// Origins (sorted) of the 8³ blocks inside the mesh that hold no band voxel.
/// Blocks are classified in groups of 4³ where the group's centre is farther
/// from the surface than the group's half-diagonal (one winding query for 64
/// blocks), else one by one by the winding number at the block's centre.
pub fn interior_blocks(
    leaves: &[Leaf],
    bvh: &Bvh,
    winding: &WindingNumber,
    w: f64,
) -> Vec<[i32; 3]> {
    let Some(root) = bvh.nodes.first() else {
        return Vec::new();
    };
    let band: std::collections::HashSet<[i32; 3]> = leaves.iter().map(|l| l.origin).collect();
    let reach = DVec3::splat(w + 1.0);
    let (klo, khi) = (
        leaf_key((root.lo - reach).floor().as_ivec3()),
        leaf_key((root.hi + reach).ceil().as_ivec3()),
    );
    const G: i32 = 4;
    let (glo, ghi) = (
        IVec3::new(
            klo.x.div_euclid(G),
            klo.y.div_euclid(G),
            klo.z.div_euclid(G),
        ),
        IVec3::new(
            khi.x.div_euclid(G),
            khi.y.div_euclid(G),
            khi.z.div_euclid(G),
        ),
    );
    let mut groups = Vec::new();
    for x in glo.x..=ghi.x {
        for y in glo.y..=ghi.y {
            for z in glo.z..=ghi.z {
                groups.push(IVec3::new(x, y, z));
            }
        }
    }
    let half_diag = (3.0f64).sqrt() * (G * LEAF_DIM) as f64 / 2.0;
    let mut out: Vec<[i32; 3]> = groups
        .par_iter()
        .flat_map_iter(|g| {
            let keys: Vec<IVec3> = (0..G * G * G)
                .map(|n| *g * G + IVec3::new(n / (G * G), (n / G) % G, n % G))
                .filter(|k| k.cmpge(klo).all() && k.cmple(khi).all())
                .filter(|k| !band.contains(&(*k * LEAF_DIM).to_array()))
                .collect();
            let centre =
                (*g * G * LEAF_DIM).as_dvec3() + DVec3::splat((G * LEAF_DIM) as f64 / 2.0 - 0.5);
            let clear = bvh.closest_within(centre, half_diag + 1.0).is_none();
            let inside: Vec<[i32; 3]> = if clear {
                if winding.inside(centre) {
                    keys.iter().map(|k| (*k * LEAF_DIM).to_array()).collect()
                } else {
                    Vec::new()
                }
            } else {
                keys.iter()
                    .filter(|k| winding.inside((**k * LEAF_DIM).as_dvec3() + DVec3::splat(3.5)))
                    .map(|k| (*k * LEAF_DIM).to_array())
                    .collect()
            };
            inside
        })
        .collect();
    out.sort_unstable();
    out
}

/// Activates every voxel inside the mesh with its exact distance (negative):
/// the inside voxels of band leaves beyond the band, and every voxel of the
/// interior blocks, which become leaves. Leaves stay sorted by origin.
pub fn fill_interior(leaves: &mut Vec<Leaf>, interior: &[[i32; 3]], bvh: &Bvh, voxel_size: f64) {
    let exact = |p: DVec3| {
        bvh.closest(p)
            .map(|h| -(h.distance * voxel_size) as f32)
            .unwrap_or(0.0)
    };
    let pos = |o: [i32; 3], n: usize| {
        DVec3::new(
            (o[0] + (n >> 6) as i32) as f64,
            (o[1] + ((n >> 3) & 7) as i32) as f64,
            (o[2] + (n & 7) as i32) as f64,
        )
    };
    leaves.par_iter_mut().for_each(|leaf| {
        for n in 0..LEAF_VOXELS {
            if !leaf.is_on(n) && leaf.values[n] < 0.0 {
                let v = exact(pos(leaf.origin, n));
                leaf.set_on(n, v);
            }
        }
    });
    let filled: Vec<Leaf> = interior
        .par_iter()
        .map(|&o| {
            let mut leaf = Leaf::new(o, 0.0);
            for n in 0..LEAF_VOXELS {
                leaf.set_on(n, exact(pos(o, n)));
            }
            leaf
        })
        .collect();
    leaves.extend(filled);
    leaves.sort_unstable_by_key(|l| l.origin);
}

/// Repairs signs that contradict the distance field: a signed distance is
/// 1-Lipschitz, so two axis neighbours (one voxel apart) can differ by at
/// most one voxel. Where the pseudo-normal gave a voxel the wrong side (two
/// parts whose faces coincide, such as a capital resting on a shaft: the
/// nearest face may be either part's, facing either way), its value and its
/// neighbour's differ by nearly twice their distance. Every voxel of such a
/// pair is signed again by the winding number at its centre (`winding` over
/// index-space triangles). Returns the number of voxels signed again.
pub fn repair_signs(leaves: &mut [Leaf], winding: &WindingNumber, voxel_size: f64) -> u64 {
    use std::collections::HashMap;
    let at: HashMap<[i32; 3], usize> = leaves
        .iter()
        .enumerate()
        .map(|(i, l)| (l.origin, i))
        .collect();
    let limit = (1.0 + 1e-3) * voxel_size;
    let value = |ijk: [i32; 3]| -> Option<f32> {
        let o = ijk.map(|c| c.div_euclid(LEAF_DIM) * LEAF_DIM);
        let leaf = &leaves[*at.get(&o)?];
        let d = [0, 1, 2].map(|a| (ijk[a] - o[a]) as usize);
        let n = (d[0] << 6) | (d[1] << 3) | d[2];
        leaf.is_on(n).then(|| leaf.values[n])
    };
    let marked: Vec<Vec<usize>> = leaves
        .par_iter()
        .map(|leaf| {
            let mut out = Vec::new();
            for n in 0..LEAF_VOXELS {
                if !leaf.is_on(n) {
                    continue;
                }
                let c = leaf.coord(n);
                let v = leaf.values[n];
                let bad = (0..3).any(|a| {
                    [-1, 1].iter().any(|&s| {
                        let mut q = c;
                        q[a] += s;
                        value(q).is_some_and(|u| ((u - v).abs() as f64) > limit)
                    })
                });
                if bad {
                    out.push(n);
                }
            }
            out
        })
        .collect();
    let count = marked.iter().map(|m| m.len() as u64).sum();
    leaves
        .par_iter_mut()
        .zip(marked.par_iter())
        .for_each(|(leaf, list)| {
            for &n in list {
                let c = leaf.coord(n);
                let p = DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64);
                let d = leaf.values[n].abs();
                leaf.values[n] = if winding.inside(p) { -d } else { d };
            }
        });
    count
}
