//! **Limestone**: seams at the boundaries of a log-normal sequence (mean
//! `spacing`, cv `spacing_cv`), each displaced by toothed ridged noise
//! `t_k(p) = seam_amplitude (fbm of (1 - |N|)² at p / seam_scale)` (the
//! stylolite teeth) with its own strength and width, dying out along the
//! bedding: `S = a_k smoothstep(-0.25, 0.15, N(p / 8 seam_scale)) G(d / w_k)`,
//! d the distance along n from the toothed seam.
//! Seam strengths a_k are 0.3 to 1, half-widths w_k 0.01 to 0.04 `spacing`.
//! Fossils: in cells of 2.5 `fossil_size`, a share `fossils` hold a shell: half
//! an ellipsoidal shell, flattened 3× along n (compaction), of radius r from 0.5
//! to 1.5 `fossil_size` and wall 0.2 r: `F = G((|x| - r) / 0.2 r)` on its
//! convex side, x the point from the shell's centre in the flattened frame.
//! `v = 2 + S` where S > 0.1 and S ≥ F, else `1 + F` where F > 0.1, else
//! `0.5 (0.5 + fbm_4((p·e₁, p·e₂, 4 p·n) / 5 cm))` (micrite, its mottles
//! flattened along the bedding by compaction; its crystals are microns, so no
//! grain speckle). The seam and shell phases' shares must stay below the
//! volume their features fill (tested for the preset), or the cut between
//! phases falls into the next feature down.

use super::frame::{Frame, Sequence, SEQUENCE_LEN};
use super::noise::{
    gaussian, hash_cell, hash_index, smoothstep, unit, Noise, FOSSIL, O3, O4, SEAM,
};
use crate::quarry::spec::LimestoneSpec;
use glam::DVec3;

#[derive(Clone, Debug)]
pub(super) struct Seams {
    frame: Frame,
    pub(super) seq: Sequence,
    /// Strength and half-width (m) of the seam at the base of each layer.
    seams: Vec<(f64, f64)>,
    amplitude: f64,
    inv_seam_scale: f64,
    fossil_cell: f64,
    fossil_size: f64,
    fossils: f64,
}

impl Seams {
    pub(super) fn new(l: &LimestoneSpec, seed: u64) -> Seams {
        let seq = Sequence::new(seed, SEAM, l.spacing, l.spacing_cv);
        let seams = (0..SEQUENCE_LEN as i64)
            .map(|k| {
                let h = |salt: u64| hash_index(seed, k, SEAM ^ (salt << 8));
                (0.3 + 0.7 * h(1), l.spacing * (0.01 + 0.03 * h(2)))
            })
            .collect();
        Seams {
            frame: Frame::new(l.normal),
            seq,
            seams,
            amplitude: l.seam_amplitude,
            inv_seam_scale: 1.0 / l.seam_scale,
            fossil_cell: 2.5 * l.fossil_size.max(1e-9),
            fossil_size: l.fossil_size,
            fossils: l.fossils,
        }
    }

    /// The field v at `p` (meters, stone frame).
    pub(super) fn field(&self, n: &Noise, p: DVec3) -> f64 {
        let h = p.dot(self.frame.n);
        let (k, base, t) = self.seq.locate(h);
        let q = self.frame.local(p, 0.0) * self.inv_seam_scale;
        let seam = |j: usize, at: f64| {
            let (strength, width) = self.seams[j % self.seams.len()];
            let o = DVec3::new(j as f64 * 3.7, j as f64 * 1.3, 0.0);
            let teeth = self.amplitude * n.ridged(q + o, 3);
            // Stylolites die out and start again along the bedding.
            let fade = smoothstep(-0.25, 0.15, n.noise(q * 0.125 + o + O4));
            strength * fade * gaussian((h - at - teeth) / width)
        };
        let sv = seam(k, base).max(seam(k + 1, base + t));
        let fv = self.fossil(n, p);
        if sv > 0.1 && sv >= fv {
            2.0 + sv
        } else if fv > 0.1 {
            1.0 + fv
        } else {
            // Micrite crystals are microns: no grain speckle.
            0.5 * (0.5 + n.fbm(self.frame.local(p, 4.0) * (1.0 / 0.05) + O3, 4))
        }
    }

    /// The largest shell value of the fossils in the 27 cells around p.
    fn fossil(&self, n: &Noise, p: DVec3) -> f64 {
        if self.fossil_size <= 0.0 || self.fossils <= 0.0 {
            return 0.0;
        }
        let q = p / self.fossil_cell;
        let base = q.floor();
        let mut best = 0.0f64;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let c = [
                        (base.x as i64).wrapping_add(dx),
                        (base.y as i64).wrapping_add(dy),
                        (base.z as i64).wrapping_add(dz),
                    ];
                    let h = |salt| unit(hash_cell(n.seed, c, FOSSIL ^ salt));
                    if h(0) >= self.fossils {
                        continue;
                    }
                    let centre =
                        DVec3::new(c[0] as f64 + h(1), c[1] as f64 + h(2), c[2] as f64 + h(3))
                            * self.fossil_cell;
                    let r = self.fossil_size * (0.5 + h(4));
                    // Shells lie flat on the bedding: a third as tall along n.
                    let x = self.frame.local(p - centre, 3.0);
                    // The convex side of the shell faces a random way in the plane.
                    let ang = std::f64::consts::TAU * h(5);
                    if x.x * ang.cos() + x.y * ang.sin() < -0.3 * r {
                        continue;
                    }
                    best = best.max(gaussian((x.length() - r) / (0.2 * r)));
                }
            }
        }
        best
    }
}
