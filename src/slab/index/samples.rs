//! The surface samples a cage is measured on: points standing for equal
//! shares of the input surface, those facing air connected to the outside,
//! and the fraction of them inside the slabs.

use super::SlabIndex;
use glam::DVec3;
use rayon::prelude::*;

/// Most area one surface sample of the measures stands for, as a share of
/// the whole surface: 1e-5, so that the coverage goal's 1e-4 is ten samples'
/// worth even on a coarse mesh (one of the teapot's triangles is 6e-4 of its
/// area, and four samples per triangle gave it samples of 1.6e-4).
pub const SAMPLE_AREA: f64 = 1e-5;

/// Sample points on a triangle mesh for the measures: [`samples_at`] with
/// at most [`SAMPLE_AREA`] of the whole area per sample.
pub fn surface_samples(tris: &[[DVec3; 3]]) -> Vec<(DVec3, f64)> {
    samples_at(tris, SAMPLE_AREA).0
}

/// Sample points on a triangle mesh: the centroids of the m² congruent
/// sub-triangles of each triangle, with their areas, and the index of each
/// sample's triangle. m is 2, or more where a triangle is large: the least m
/// that makes every sub-triangle at most `share` of the whole area
/// (`f64::INFINITY`: m = 2 everywhere, four samples per triangle).
pub fn samples_at(tris: &[[DVec3; 3]], share: f64) -> (Vec<(DVec3, f64)>, Vec<u32>) {
    let area_of = |t: &[DVec3; 3]| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
    let total: f64 = tris.iter().map(area_of).sum();
    let most = share * total;
    let mut out = Vec::with_capacity(tris.len() * 4);
    let mut of = Vec::with_capacity(tris.len() * 4);
    for (n, t) in tris.iter().enumerate() {
        let area = area_of(t);
        let (a, b, c) = (t[0], t[1], t[2]);
        // The sub-triangles per side. Over the mesh, Σ m² is at most
        // 1/share + 2 √(n/share) + 4n for n triangles, whatever their sizes.
        let m = if most.is_finite() && most > 0.0 && area > 4.0 * most {
            (area / most).sqrt().ceil() as usize
        } else {
            2
        };
        if m == 2 {
            let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
            for s in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
                out.push(((s[0] + s[1] + s[2]) / 3.0, area * 0.25));
            }
            of.extend([n as u32; 4]);
            continue;
        }
        // Barycentric grid of step 1/m: "up" sub-triangles have their
        // centroid at ((i + 1/3)/m, (j + 1/3)/m), "down" ones at
        // ((i + 2/3)/m, (j + 2/3)/m).
        let (e1, e2) = (b - a, c - a);
        let each = area / (m * m) as f64;
        let mf = m as f64;
        for j in 0..m {
            for i in 0..m - j {
                let (u, v) = ((i as f64 + 1.0 / 3.0) / mf, (j as f64 + 1.0 / 3.0) / mf);
                out.push((a + e1 * u + e2 * v, each));
            }
        }
        for j in 0..m - 1 {
            for i in 0..m - 1 - j {
                let (u, v) = ((i as f64 + 2.0 / 3.0) / mf, (j as f64 + 2.0 / 3.0) / mf);
                out.push((a + e1 * u + e2 * v, each));
            }
        }
        of.resize(out.len(), n as u32);
    }
    (out, of)
}

/// Lattice spacing of the sealed-pocket fill, as a fraction of the mesh's
/// bounding-box diagonal.
pub const SEALED_SPACING: f64 = 1.0 / 256.0;

/// The surface samples a skin of slabs must cover, and the shares of the
/// area left out (fractions of the whole input surface area).
#[derive(Clone, Debug, PartialEq)]
pub struct Exposed {
    /// (point, area) of each sample that bounds the solid and faces air
    /// connected to the outside.
    pub samples: Vec<(DVec3, f64)>,
    /// Area of sheets buried inside (or floating outside) the solid.
    pub buried: f64,
    /// Area that bounds the solid but faces a sealed pocket of air
    /// (`crate::mesh::exterior`): the voids between stacked parts.
    pub sealed: f64,
}

/// The samples of [`samples_at`] (at most `share` of the area each) that
/// bound the solid and face the outside air. A sample bounds the solid where
/// the generalized winding number a distance `eps` off its triangle is
/// inside (> ½) on one side and outside on the other; sheets buried inside
/// the solid (the teapot's spout
/// and handle running on inside its body) or outside it are left out
/// (`buried`). Of those, samples whose air side is a sealed pocket (by a
/// flood fill of the outside air at [`SEALED_SPACING`] of the diagonal) are
/// left out too (`sealed`): no weather reaches them.
pub fn exposed_samples(
    tris: &[[DVec3; 3]],
    bvh: &crate::mesh::Bvh,
    winding: &crate::mesh::WindingNumber,
    eps: f64,
    share: f64,
) -> Exposed {
    exposed_with(tris, bvh, winding, eps, share, &mut None)
}

/// [`exposed_samples`] at each of `shares`, with one flood fill of the
/// outside air for all.
pub fn exposed_samples_at(
    tris: &[[DVec3; 3]],
    bvh: &crate::mesh::Bvh,
    winding: &crate::mesh::WindingNumber,
    eps: f64,
    shares: &[f64],
) -> Vec<Exposed> {
    let mut exterior = None;
    shares
        .iter()
        .map(|&share| exposed_with(tris, bvh, winding, eps, share, &mut exterior))
        .collect()
}

/// [`exposed_samples`], with the flood fill of the outside air made once
/// into `exterior` (`None` until a set of samples with an air side needs
/// it; it depends on the mesh alone, so every set gets what a fill of its
/// own would give).
fn exposed_with(
    tris: &[[DVec3; 3]],
    bvh: &crate::mesh::Bvh,
    winding: &crate::mesh::WindingNumber,
    eps: f64,
    share: f64,
    exterior: &mut Option<crate::mesh::exterior::Exterior>,
) -> Exposed {
    let (all, of) = samples_at(tris, share);
    let total: f64 = all.iter().map(|s| s.1).sum();
    let (lo, hi) = tris
        .iter()
        .flatten()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    let diagonal = (hi - lo).length();
    // The air side of each bounding sample (None: buried or degenerate).
    let air: Vec<Option<DVec3>> = all
        .par_iter()
        .enumerate()
        .map(|(n, (p, _))| {
            let t = &tris[of[n] as usize];
            let nrm = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
            if nrm == DVec3::ZERO {
                return None;
            }
            let a = winding.inside(*p + nrm * eps);
            let b = winding.inside(*p - nrm * eps);
            (a != b).then_some(if a { -nrm } else { nrm })
        })
        .collect();
    if exterior.is_none() && diagonal > 0.0 && air.iter().any(Option::is_some) {
        *exterior = Some(crate::mesh::exterior::Exterior::new(
            bvh,
            lo,
            hi,
            SEALED_SPACING * diagonal,
        ));
    }
    let sealed: Vec<bool> = all
        .par_iter()
        .zip(&air)
        .map(|((p, _), a)| match (a, &*exterior) {
            (Some(n), Some(ext)) => ext.sealed(winding, *p + *n * (0.75 * ext.spacing())),
            _ => false,
        })
        .collect();
    let share = |keep: &dyn Fn(usize) -> bool| -> f64 {
        let a: f64 = (0..all.len()).filter(|&i| keep(i)).map(|i| all[i].1).sum();
        // (+ 0.0: an empty sum is -0.0.)
        if total > 0.0 {
            a / total + 0.0
        } else {
            0.0
        }
    };
    let buried = share(&|i| air[i].is_none());
    let sealed_share = share(&|i| air[i].is_some() && sealed[i]);
    let samples = (0..all.len())
        .filter(|&i| air[i].is_some() && !sealed[i])
        .map(|i| all[i])
        .collect();
    Exposed {
        samples,
        buried,
        sealed: sealed_share,
    }
}

/// Fraction of the total area of `samples` inside some slab, and the indices
/// of the samples outside every slab.
pub fn coverage(index: &SlabIndex, samples: &[(DVec3, f64)]) -> (f64, Vec<usize>) {
    let inside: Vec<bool> = samples
        .par_iter()
        .map(|(p, _)| index.locate(*p).is_some())
        .collect();
    let total: f64 = samples.iter().map(|s| s.1).sum();
    let covered: f64 = samples
        .iter()
        .zip(&inside)
        .filter(|(_, &i)| i)
        .map(|(s, _)| s.1)
        .sum();
    let missed = inside
        .iter()
        .enumerate()
        .filter(|(_, &i)| !i)
        .map(|(n, _)| n)
        .collect();
    let frac = if total > 0.0 { covered / total } else { 1.0 };
    (frac, missed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_of_samples_made_together_are_the_sets_made_apart() {
        // A unit box with a cavity (an inward box of side 0.4): the cavity's
        // walls bound the solid but face sealed air, 0.96 of 6.96 of the
        // area. The sets at two shares, made with one flood fill, are what
        // each gives alone.
        use crate::slab::cage::nets::tests_support::box_tris;
        let mut tris = box_tris(DVec3::ZERO, DVec3::ONE);
        tris.extend(
            box_tris(DVec3::splat(0.3), DVec3::splat(0.7))
                .into_iter()
                .map(|t| [t[0], t[2], t[1]]),
        );
        let bvh = crate::mesh::Bvh::new(&tris[..]);
        let winding = crate::mesh::WindingNumber::new(&bvh);
        let shares = [f64::INFINITY, 1e-3];
        let together = exposed_samples_at(&tris, &bvh, &winding, 1e-5, &shares);
        for (set, &share) in together.iter().zip(&shares) {
            assert_eq!(*set, exposed_samples(&tris, &bvh, &winding, 1e-5, share));
            assert!((set.sealed - 0.96 / 6.96).abs() < 1e-12, "{}", set.sealed);
            assert_eq!(set.buried, 0.0);
        }
        assert_eq!(together[0].samples.len(), 4 * 12);
        assert!(together[1].samples.len() > 10 * together[0].samples.len());
    }

    #[test]
    fn large_triangles_are_sampled_finer_and_small_ones_as_before() {
        // One large triangle among 1,000 specks: its samples each stand for
        // at most SAMPLE_AREA of the whole, lie inside it, add up to its
        // area and estimate the area on one side of a line to 1/m.
        let big = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let mut tris = vec![big];
        for k in 0..1000 {
            let o = DVec3::new(2.0 + k as f64 * 1e-2, 0.0, 0.0);
            tris.push([o, o + DVec3::X * 1e-3, o + DVec3::Y * 2e-3]);
        }
        let total = 0.5 + 1000.0 * 1e-6;
        let samples = surface_samples(&tris);
        let of_big: Vec<&(DVec3, f64)> = samples.iter().filter(|s| s.0.x < 1.5).collect();
        let sum: f64 = of_big.iter().map(|s| s.1).sum();
        assert!((sum - 0.5).abs() < 1e-12, "{sum}");
        assert!(of_big
            .iter()
            .all(|s| s.1 <= SAMPLE_AREA * total * (1.0 + 1e-12)));
        assert!(of_big.len() > 90_000, "{}", of_big.len());
        assert!(of_big
            .iter()
            .all(|s| s.0.x > 0.0 && s.0.y > 0.0 && s.0.x + s.0.y < 1.0 && s.0.z == 0.0));
        let mean = of_big.iter().map(|s| s.0 * s.1).sum::<DVec3>() / sum;
        assert!(
            mean.distance(DVec3::new(1.0, 1.0, 0.0) / 3.0) < 1e-9,
            "{mean}"
        );
        let left: f64 = of_big.iter().filter(|s| s.0.x < 0.5).map(|s| s.1).sum();
        assert!((left / sum - 0.75).abs() < 0.005, "{}", left / sum);
        // A speck keeps the four midpoint-subdivision centroids.
        let [a, b, c] = tris[1];
        let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
        let want = [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            .map(|t| (t[0] + t[1] + t[2]) / 3.0);
        let got: Vec<DVec3> = samples[of_big.len()..of_big.len() + 4]
            .iter()
            .map(|s| s.0)
            .collect();
        assert_eq!(got, want);
    }
}
