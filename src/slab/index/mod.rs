//! A uniform grid over the slabs' bounding boxes, to find the slabs that may
//! contain a point ([`SlabIndex`]); the surface samples a cage is measured
//! on and its coverage (`samples`); its quality: inversion and overlaps
//! (`quality`).

pub(crate) mod quality;
pub(crate) mod samples;

pub use quality::*;
pub use samples::*;

use super::geometry::Slab;
use glam::DVec3;

/// Local-coordinate margin within which a point counts as inside a slab when
/// measuring coverage (points on shared faces belong to both).
pub const INSIDE_EPS: f64 = 1e-6;
/// How far inside another slab (in its local coordinates) a point must lie
/// to count as an overlap: shared faces and rounding are not overlaps.
pub const OVERLAP_EPS: f64 = 1e-3;

/// Slab bounding boxes binned on a uniform grid.
pub struct SlabIndex<'a> {
    slabs: &'a [Slab],
    lo: DVec3,
    cell: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
    /// Per slab: its corners' bounding box and [`Hull`].
    boxes: Vec<(DVec3, DVec3)>,
    hulls: Vec<Hull>,
}

/// A box around a slab in its own frame (axes along its mean u edge, the
/// part of its mean v edge across that, and their cross product): the
/// corners' extents along each axis, padded by 1e-5 of the slab's size;
/// and the same extents along the normals of its six faces, padded by 1e-4.
/// A trilinear volume lies in the convex hull of its corners (its weights
/// are non-negative and sum to 1), so a point outside these nine slabs of
/// space is outside the slab, and the Newton inversion (with its fallback
/// of 125 seeds when the first try fails, as it mostly does for points
/// outside) need not run. A slab slanted across the world axes fills a
/// small part of its axis-aligned box; the box in its frame is much
/// tighter, and the faces' normals cut off what lies just beyond a curved
/// or tapered slab's faces, such as a surface sample under its inner shell.
/// The faces' bounds change no answer: every point [`SlabIndex::contains`]
/// accepts lies within 1.3e-5 of the size outside the corners' hull (a
/// residual of 1e-5 and coordinates [`INSIDE_EPS`] past the faces), inside
/// their padding (the box's padding is as it was before they were added).
#[derive(Clone, Copy, Debug)]
struct Hull {
    axes: [DVec3; 9],
    lo: [f64; 9],
    hi: [f64; 9],
}

impl Hull {
    fn new(s: &Slab) -> Self {
        let c = &s.corners;
        let du = c[1] - c[0] + c[3] - c[2] + c[5] - c[4] + c[7] - c[6];
        let dv = c[2] - c[0] + c[3] - c[1] + c[6] - c[4] + c[7] - c[5];
        let e0 = du.normalize_or(DVec3::X);
        let e1 = (dv - e0 * dv.dot(e0)).normalize_or(e0.any_orthonormal_vector());
        // The six faces' normals (the cross product of each face's
        // diagonals), zero where a face has collapsed.
        let face = |bit: usize| {
            // The other two bits of the corner index (u = 1, v = 2, w = 4).
            let (b1, b2) = match bit {
                1 => (2, 4),
                2 => (1, 4),
                _ => (1, 2),
            };
            [0, bit].map(|f| {
                let x = |i: usize, j: usize| c[f | (i * b1) | (j * b2)];
                (x(1, 1) - x(0, 0))
                    .cross(x(0, 1) - x(1, 0))
                    .normalize_or_zero()
            })
        };
        let [u0, u1] = face(1);
        let [v0, v1] = face(2);
        let [w0, w1] = face(4);
        let axes = [e0, e1, e0.cross(e1), u0, u1, v0, v1, w0, w1];
        // The box (first three axes) pads by 1e-5 of the slab's size, as
        // before; the faces' slabs by ten times that, more than any point
        // that `contains` accepts can lie outside the corners' hull.
        let size = s.size();
        let mut lo = [f64::INFINITY; 9];
        let mut hi = [f64::NEG_INFINITY; 9];
        for p in c {
            for a in 0..9 {
                let pad = if a < 3 { 1e-5 } else { 1e-4 } * size;
                let x = p.dot(axes[a]);
                lo[a] = lo[a].min(x - pad);
                hi[a] = hi[a].max(x + pad);
            }
        }
        Hull { axes, lo, hi }
    }

    fn holds(&self, p: DVec3) -> bool {
        (0..9).all(|a| {
            let x = p.dot(self.axes[a]);
            x >= self.lo[a] && x <= self.hi[a]
        })
    }
}

impl<'a> SlabIndex<'a> {
    pub fn new(slabs: &'a [Slab]) -> Self {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        let mut mean = 0.0;
        for s in slabs {
            let (a, b) = s.bounds();
            lo = lo.min(a);
            hi = hi.max(b);
            mean += (b - a).max_element();
        }
        if slabs.is_empty() {
            return SlabIndex {
                slabs,
                lo: DVec3::ZERO,
                cell: 1.0,
                dims: [0; 3],
                cells: Vec::new(),
                boxes: Vec::new(),
                hulls: Vec::new(),
            };
        }
        mean /= slabs.len() as f64;
        // About one slab per cell, at most 64³ cells.
        let ext = hi - lo;
        let cell = mean.max(ext.max_element() / 64.0).max(f64::MIN_POSITIVE);
        let dims = [0, 1, 2].map(|a| ((ext[a] / cell).floor() as usize + 1).min(65));
        let mut cells = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        let mut index = SlabIndex {
            slabs,
            lo,
            cell,
            dims,
            cells: Vec::new(),
            boxes: slabs.iter().map(Slab::bounds).collect(),
            hulls: slabs.iter().map(Hull::new).collect(),
        };
        for (n, s) in slabs.iter().enumerate() {
            let (a, b) = s.bounds();
            let (ca, cb) = (index.cell_of(a), index.cell_of(b));
            for i in ca[0]..=cb[0] {
                for j in ca[1]..=cb[1] {
                    for k in ca[2]..=cb[2] {
                        cells[(i * dims[1] + j) * dims[2] + k].push(n as u32);
                    }
                }
            }
        }
        index.cells = cells;
        index
    }

    fn cell_of(&self, p: DVec3) -> [usize; 3] {
        let r = (p - self.lo) / self.cell;
        [0, 1, 2].map(|a| (r[a].max(0.0) as usize).min(self.dims[a].saturating_sub(1)))
    }

    /// Slabs whose bounding boxes meet the box [lo, hi] (ascending, once
    /// each).
    pub fn meeting(&self, lo: DVec3, hi: DVec3) -> Vec<u32> {
        if self.cells.is_empty() {
            return Vec::new();
        }
        let (ca, cb) = (self.cell_of(lo), self.cell_of(hi));
        let mut found = Vec::new();
        for i in ca[0]..=cb[0] {
            for j in ca[1]..=cb[1] {
                for k in ca[2]..=cb[2] {
                    let list = &self.cells[(i * self.dims[1] + j) * self.dims[2] + k];
                    found.extend(list.iter().copied().filter(|&s| {
                        let (a, b) = self.boxes[s as usize];
                        a.cmple(hi).all() && b.cmpge(lo).all()
                    }));
                }
            }
        }
        found.sort_unstable();
        found.dedup();
        found
    }

    /// Slabs whose bounding box and hull (`Hull`) contain `p`.
    pub fn candidates(&self, p: DVec3) -> impl Iterator<Item = u32> + '_ {
        let list: &[u32] = if self.cells.is_empty() {
            &[]
        } else {
            let c = self.cell_of(p);
            &self.cells[(c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]]
        };
        list.iter().copied().filter(move |&s| self.may_hold(s, p))
    }

    /// Whether slab `s`'s bounding box and [`Hull`] contain `p` (the cheap
    /// tests before the inverse map).
    fn may_hold(&self, s: u32, p: DVec3) -> bool {
        let (a, b) = self.boxes[s as usize];
        p.cmpge(a).all() && p.cmple(b).all() && self.hulls[s as usize].holds(p)
    }

    /// The first slab (lowest index) containing `p`, with its local coordinates.
    pub fn locate(&self, p: DVec3) -> Option<(u32, DVec3)> {
        self.candidates(p)
            .find_map(|s| self.contains(s, p).map(|uvw| (s, uvw)))
    }

    /// The local coordinates of `p` in slab `s` if it lies there (inverse
    /// within 1e-5 of the slab's size, coordinates within [`INSIDE_EPS`]).
    fn contains(&self, s: u32, p: DVec3) -> Option<DVec3> {
        if !self.hulls[s as usize].holds(p) {
            return None;
        }
        let slab = &self.slabs[s as usize];
        let inv = slab.inverse(p);
        (inv.residual <= 1e-5 * slab.size() && inv.inside(INSIDE_EPS)).then_some(inv.uvw)
    }

    /// [`SlabIndex::locate`] when it gives slab `s`: the local coordinates
    /// of `p` in `s` if `s` is the first slab containing it, else `None`.
    /// Inverts only `s` unless `p` lies in it, then the lower candidates.
    pub fn locate_as(&self, s: u32, p: DVec3) -> Option<DVec3> {
        let (a, b) = self.boxes[s as usize];
        if !(p.cmpge(a).all() && p.cmple(b).all()) {
            return None;
        }
        let uvw = self.contains(s, p)?;
        let lower = self
            .candidates(p)
            .take_while(|&c| c < s)
            .any(|c| self.contains(c, p).is_some());
        (!lower).then_some(uvw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn unit(at: DVec3) -> Slab {
        let inner = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y].map(|p| p + at);
        Slab::from_shells(inner, inner.map(|p| p + DVec3::Z))
    }

    #[test]
    fn the_faces_cut_off_what_the_frame_box_holds_beside_a_tapered_slab() {
        // Columns spread from the unit square at z = 0 to [-0.5, 1.5]² at
        // z = 1; beside the u = 0 face, at z = 0.1, the face is at x = -0.05.
        let inner = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let outer =
            inner.map(|p| (p - DVec3::new(0.5, 0.5, 0.0)) * 2.0 + DVec3::new(0.5, 0.5, 1.0));
        let slab = Slab::from_shells(inner, outer);
        let hull = Hull::new(&slab);
        let beside = DVec3::new(-0.4, 0.5, 0.1);
        let box_only = (0..3).all(|a| {
            let x = beside.dot(hull.axes[a]);
            x >= hull.lo[a] && x <= hull.hi[a]
        });
        assert!(box_only, "the frame box alone holds it");
        assert!(!hull.holds(beside));
        assert!(hull.holds(DVec3::new(-0.04, 0.5, 0.1)));
        assert!(slab.inverse(beside).uvw.x < 0.0);
    }

    proptest::proptest! {
        /// Every point of a distorted, tilted slab lies in its frame box
        /// (the box may only reject points outside the slab), and a point
        /// well outside the corners' hull is rejected.
        #[test]
        fn the_frame_box_holds_every_point_of_its_slab(
            jitter in proptest::collection::vec(-0.3f64..0.3, 24),
            tilt in 0.0f64..3.0,
            uvw in proptest::array::uniform3(0.0f64..=1.0),
        ) {
            let rot = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), tilt);
            let corners: [DVec3; 8] = std::array::from_fn(|c| {
                let base = DVec3::new((c & 1) as f64, ((c >> 1) & 1) as f64, 0.2 * (c >> 2) as f64);
                rot * (base + DVec3::new(jitter[3 * c], jitter[3 * c + 1], 0.3 * jitter[3 * c + 2]))
            });
            let slab = Slab::new(corners);
            let hull = Hull::new(&slab);
            proptest::prop_assert!(hull.holds(slab.point(DVec3::from(uvw))));
            // So does every point `contains` could accept: coordinates up to
            // INSIDE_EPS past a face, and a residual of 1e-5 of the size.
            let past = DVec3::from(uvw) * (1.0 + 2.0 * INSIDE_EPS) - DVec3::splat(INSIDE_EPS);
            let off = rot * DVec3::new(jitter[0], jitter[1], jitter[2]).normalize_or(DVec3::X);
            proptest::prop_assert!(hull.holds(slab.point(past) + off * (1e-5 * slab.size())));
            let centre = slab.point(DVec3::splat(0.5));
            proptest::prop_assert!(!hull.holds(centre + rot * DVec3::new(5.0, 0.0, 0.0)));
        }
    }

    #[test]
    fn neighbours_do_not_overlap_and_shifted_copies_do() {
        let slabs = vec![
            unit(DVec3::ZERO),
            unit(DVec3::X),
            unit(DVec3::new(0.5, 0.5, 0.0)),
        ];
        let index = SlabIndex::new(&slabs);
        let pairs = overlapping_pairs(&slabs, &index, 4);
        assert_eq!(pairs, vec![(0, 2), (1, 2)]);
        assert_eq!(
            index.locate(DVec3::new(1.5, 0.2, 0.5)).map(|x| x.0),
            Some(1)
        );
        assert!(index.locate(DVec3::new(0.2, 0.2, 1.5)).is_none());
        let tri = [[
            DVec3::new(0.1, 0.1, 0.5),
            DVec3::new(0.9, 0.1, 0.5),
            DVec3::new(0.1, 0.9, 1.5),
        ]];
        let (frac, missed) = coverage(&index, &surface_samples(&tri));
        // The plane z = 0.5 + 1.25 (y - 0.1) leaves the slabs (z <= 1) at
        // y = 0.5: three quarters of the triangle's area lie inside.
        assert!((frac - 0.75).abs() < 0.005, "{frac}");
        assert!(!missed.is_empty());
    }
}
