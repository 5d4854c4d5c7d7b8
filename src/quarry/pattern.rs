//! The solid procedural textures of the quarry (Dorsey et al. 1999, section 4.2),
//! each mapping a point p (meters, stone frame) to a number u in [0, 1) that picks
//! the phase by the cumulative phase shares: phase i holds the points whose u lies
//! in `[Σ_{j<i} share_j, Σ_{j≤i} share_j)`. Because u is uniformly distributed
//! over a large volume, each phase fills its share of the stone.
//!
//! Granite's u is a hash of the grain, uniform by construction. The other stones
//! compute a scalar field v(p) whose larger values mean "more vein", "more iron",
//! "more seam", and take u = F(v), F the distribution function of v estimated
//! from 32768 samples spread over a block of stone many features across (histogram
//! equalization). So the phases, listed in a stone file from low v to high v, nest:
//! a vein's core is the last phase and its halo the one before.
//!
//! Notation: N(x) is Perlin gradient noise (Perlin 1985, "An image synthesizer";
//! the `noise` crate, about ±0.5), `fbm_k(x) = Σ_{o<k} N(2^o x) / 2^o / Σ 2^-o`,
//! `(e₁, e₂, n)` an orthonormal frame with n the stone's normal, `H(c)` a hash of
//! a cell or an index to [0, 1), `G(x) = exp(-x²)`.
//!
//! - **Granite** (Worley 1996, "A cellular texture basis function"; power diagrams
//!   after Aurenhammer 1987): grid cells of `grain` m, each with a jittered feature
//!   point c and a weight `w = size_spread · H⁴` (a few heavy points); the grain
//!   of p is the cell that minimizes `|q - c|² - w` over
//!   `q = p / grain + warp · N₃(p / 2 grain)`, so
//!   heavy points grow large grains and light ones small, interlocking grains.
//!   u = H(cell).
//! - **Marble**: domain warp `p' = p + 0.8 warp L N₃(p / 2L)` (L = turbulence_scale),
//!   vein coordinate `s = p'·n / spacing + 2 turbulence fbm(p' / L)`. The level
//!   set s = k (integer) is vein k, with its own strength `a_k = H(k)^1.5` (many are
//!   faint or absent, so the visible veins are irregularly spaced), a fading
//!   `f_k(p) = smoothstep(-0.2, 0.3, N(1.3 p'/L + k φ))` along the vein, and a
//!   half-width `w(p) = vein_width · exp(1.2 N(2 p'/L))` (spacings), giving
//!   `V = a_k f_k G(|s - k| / w)`. Thin veinlets branch and wander as the zero set
//!   of an anisotropic turbulence (3× faster along n, so they lean to the main
//!   veins): `W = veinlets f' G(fbm_2(a) / 0.02)` with
//!   `a = (p'·e₁, p'·e₂, 3 p'·n) 2/L` and `f' = smoothstep(0, 0.3, N(0.9 p'/L))`.
//!   Grey clouds stretched along the veins:
//!   `C = 0.5 + fbm_4((p'·e₁, p'·e₂, 3 p'·n) / L)`.
//!   `v = max(V, W) + cloud · C + 0.015 H(p / 0.7 mm)` (the last term is the
//!   sugary calcite grain).
//! - **Sandstone**: a seeded sequence of 4096 beds of log-normal thickness (mean
//!   `spacing`, coefficient of variation `thickness_cv`: σ² = ln(1 + cv²)),
//!   repeating after their total; the height `h = p·n + 2 undulation fbm_3(p /
//!   undulation_scale)` picks bed k and the position ξ ∈ [0, 1) in it. Bed k has a
//!   value `b_k = H(k)` (its iron and clay: the phase), a lamina normal m_k (n, or
//!   for a share `cross_bedded` of the beds tilted by a dip up to `foreset_dip` in
//!   a random azimuth: cross-bed foresets), a lamina spacing λ_k, a contrast c_k
//!   and a grading g_k uniform in ±`grading`:
//!   `v = b_k + c_k sin(2π (p·m_k / λ_k + 0.6 N(p / 4λ_k))) / 2 + g_k (ξ - 1/2) +
//!   speckle (H(p / grain) - 1/2)`. Laminae 0.6 to 1.6 `lamina` apart; contrast
//!   0.2 to 0.45 in cross-bedded beds, 0.08 to 0.2 in the others.
//! - **Limestone**: seams at the boundaries of a log-normal sequence (mean
//!   `spacing`, cv `spacing_cv`), each displaced by toothed ridged noise
//!   `t_k(p) = seam_amplitude (fbm of (1 - |N|)² at p / seam_scale)` (the
//!   stylolite teeth) with its own strength and width, dying out along the
//!   bedding: `S = a_k smoothstep(-0.25, 0.15, N(p / 8 seam_scale)) G(d / w_k)`,
//!   d the distance along n from the toothed seam.
//!   Seam strengths a_k are 0.3 to 1, half-widths w_k 0.01 to 0.04 `spacing`.
//!   Fossils: in cells of 2.5 `fossil_size`, a share `fossils` hold a shell: half
//!   an ellipsoidal shell, flattened 3× along n (compaction), of radius r from 0.5
//!   to 1.5 `fossil_size` and wall 0.2 r: `F = G((|x| - r) / 0.2 r)` on its
//!   convex side, x the point from the shell's centre in the flattened frame.
//!   `v = 2 + S` where S > 0.1 and S ≥ F, else `1 + F` where F > 0.1, else
//!   `0.5 (0.5 + fbm_4((p·e₁, p·e₂, 4 p·n) / 5 cm))` (micrite, its mottles
//!   flattened along the bedding by compaction; its crystals are microns, so no
//!   grain speckle). The seam and shell phases' shares must stay below the
//!   volume their features fill (tested for the preset), or the cut between
//!   phases falls into the next feature down.
//!
//! Where each model comes from (Worley, Aurenhammer, Perlin, domain warping,
//! log-normal bed thicknesses, stylolites): `fixtures/stones/minerals.md`, "The
//! patterns", references 10 to 19.
//!
//! Perlin noise comes from the `noise` crate. Its Worley generator is not used: it
//! takes the cell value from the same hash that places the feature point and
//! searches 8 cells, which biases the phase shares; ours is a few lines.

use super::spec::{LimestoneSpec, MarbleSpec, PatternSpec, SandstoneSpec};
use glam::DVec3;
use noise::{NoiseFn, Perlin};

/// Samples of the field used to estimate its distribution function.
const CALIBRATION_SAMPLES: u64 = 1 << 15;
/// Beds or seam intervals in a sequence before it repeats.
const SEQUENCE_LEN: usize = 4096;

/// A compiled pattern with its seeded noise.
#[derive(Clone, Debug)]
pub struct Pattern {
    kind: Kind,
    perlin: Perlin,
    seed: u64,
    /// The field at the calibration samples, sorted (empty for granite).
    table: Vec<f64>,
}

#[derive(Clone, Debug)]
enum Kind {
    Cellular {
        inv_grain: f64,
        warp: f64,
        spread: f64,
    },
    Marble(Marble),
    Beds(Beds),
    Seams(Seams),
}

/// An orthonormal frame whose third axis is the stone's normal.
#[derive(Clone, Copy, Debug)]
struct Frame {
    e1: DVec3,
    e2: DVec3,
    n: DVec3,
}

impl Frame {
    fn new(normal: [f64; 3]) -> Frame {
        let n = DVec3::from(normal).normalize();
        let a = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let e1 = (a - n * n.dot(a)).normalize();
        Frame {
            e1,
            e2: n.cross(e1),
            n,
        }
    }

    /// p in the frame, with the normal component scaled by `k`.
    fn local(&self, p: DVec3, k: f64) -> DVec3 {
        DVec3::new(p.dot(self.e1), p.dot(self.e2), k * p.dot(self.n))
    }
}

#[derive(Clone, Debug)]
struct Marble {
    frame: Frame,
    inv_spacing: f64,
    turbulence: f64,
    scale: f64,
    octaves: u32,
    warp: f64,
    width: f64,
    veinlets: f64,
    cloud: f64,
}

/// Layers of log-normal thickness along the normal, repeating after `period`.
#[derive(Clone, Debug)]
struct Sequence {
    /// Top of each layer, from 0 (the base of layer 0) to `period`.
    tops: Vec<f64>,
    period: f64,
}

impl Sequence {
    fn new(seed: u64, salt: u64, mean: f64, cv: f64) -> Sequence {
        let sigma2 = (1.0 + cv * cv).ln();
        let (sigma, mu) = (sigma2.sqrt(), mean.ln() - 0.5 * sigma2);
        let mut top = 0.0;
        let tops = (0..SEQUENCE_LEN as i64)
            .map(|k| {
                top += (mu + sigma * gauss(seed, k, salt)).exp();
                top
            })
            .collect();
        Sequence { tops, period: top }
    }

    /// The layer holding height h: its index, base and thickness.
    fn locate(&self, h: f64) -> (usize, f64, f64) {
        let hm = h.rem_euclid(self.period);
        let k = self
            .tops
            .partition_point(|&t| t <= hm)
            .min(self.tops.len() - 1);
        let base = if k == 0 { 0.0 } else { self.tops[k - 1] };
        // The base in h's own period, so that h - base is the position in the layer.
        (k, h - (hm - base), self.tops[k] - base)
    }
}

#[derive(Clone, Debug)]
struct Bed {
    value: f64,
    lamina_normal: DVec3,
    inv_lamina: f64,
    contrast: f64,
    grading: f64,
}

#[derive(Clone, Debug)]
struct Beds {
    frame: Frame,
    seq: Sequence,
    beds: Vec<Bed>,
    undulation: f64,
    inv_undulation_scale: f64,
    inv_grain: f64,
    speckle: f64,
}

#[derive(Clone, Debug)]
struct Seams {
    frame: Frame,
    seq: Sequence,
    /// Strength and half-width (m) of the seam at the base of each layer.
    seams: Vec<(f64, f64)>,
    amplitude: f64,
    inv_seam_scale: f64,
    fossil_cell: f64,
    fossil_size: f64,
    fossils: f64,
}

pub use crate::hash::mix64;

fn hash_cell(seed: u64, c: [i64; 3], salt: u64) -> u64 {
    let mut h = mix64(seed ^ salt);
    for v in c {
        h = mix64(h ^ (v as u64));
    }
    h
}

/// A hash to [0, 1) with 53 bits.
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// H(k) for an index.
fn hash_index(seed: u64, k: i64, salt: u64) -> f64 {
    unit(hash_cell(seed, [k, 0, 0], salt))
}

/// A standard normal number for index k (Box-Muller).
fn gauss(seed: u64, k: i64, salt: u64) -> f64 {
    let u1 = 1.0 - hash_index(seed, k, salt);
    let u2 = hash_index(seed, k, salt ^ 0xa5a5);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// H of the cell of size 1/inv at p.
fn hash_point(seed: u64, p: DVec3, inv: f64, salt: u64) -> f64 {
    let c = (p * inv).floor();
    unit(hash_cell(seed, [c.x as i64, c.y as i64, c.z as i64], salt))
}

fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn gaussian(x: f64) -> f64 {
    (-x * x).exp()
}

const POINT_X: u64 = 0x51;
const POINT_Y: u64 = 0x52;
const POINT_Z: u64 = 0x53;
const VALUE: u64 = 0x56;
const WEIGHT: u64 = 0x57;
const VEIN: u64 = 0x61;
const GRAIN: u64 = 0x62;
const BED: u64 = 0x71;
const SEAM: u64 = 0x81;
const FOSSIL: u64 = 0x91;

const O1: DVec3 = DVec3::new(0.31, 0.17, 0.73);
const O2: DVec3 = DVec3::new(5.29, 1.91, 3.37);
const O3: DVec3 = DVec3::new(9.43, 7.61, 2.11);
const O4: DVec3 = DVec3::new(13.7, 4.13, 8.89);
const O5: DVec3 = DVec3::new(2.71, 19.3, 6.07);
const O6: DVec3 = DVec3::new(23.9, 11.3, 17.1);
const O7: DVec3 = DVec3::new(7.77, 29.1, 31.3);
const O8: DVec3 = DVec3::new(37.3, 3.33, 41.9);

impl Pattern {
    pub fn new(spec: &PatternSpec, seed: u64) -> Self {
        let kind = match spec {
            PatternSpec::Granite {
                grain,
                warp,
                size_spread,
            } => Kind::Cellular {
                inv_grain: 1.0 / grain,
                warp: *warp,
                spread: *size_spread,
            },
            PatternSpec::Marble(m) => Kind::Marble(Marble::new(m)),
            PatternSpec::Sandstone(s) => Kind::Beds(Beds::new(s, seed)),
            PatternSpec::Limestone(l) => Kind::Seams(Seams::new(l, seed)),
        };
        let mut pattern = Pattern {
            kind,
            // The noise crate seeds its permutation table with 32 bits.
            perlin: Perlin::new(mix64(seed ^ 0x9e21) as u32),
            seed,
            table: Vec::new(),
        };
        if let Some(side) = pattern.calibration_side() {
            let s = seed ^ 0xca1;
            let mut table: Vec<f64> = (0..CALIBRATION_SAMPLES)
                .map(|i| {
                    let p = DVec3::new(
                        unit(mix64(s ^ (3 * i))),
                        unit(mix64(s ^ (3 * i + 1))),
                        unit(mix64(s ^ (3 * i + 2))),
                    );
                    pattern.field((p - 0.5) * side)
                })
                .collect();
            table.sort_by(f64::total_cmp);
            pattern.table = table;
        }
        pattern
    }

    /// The side (m) of the block sampled for the distribution of the field: many
    /// veins, beds or seams across. None for granite.
    fn calibration_side(&self) -> Option<f64> {
        match &self.kind {
            Kind::Cellular { .. } => None,
            Kind::Marble(m) => Some(30.0 * m.scale.max(1.0 / m.inv_spacing)),
            Kind::Beds(b) => Some(400.0 * b.seq.period / SEQUENCE_LEN as f64),
            Kind::Seams(s) => Some(300.0 * s.seq.period / SEQUENCE_LEN as f64),
        }
    }

    /// The phase selector u in [0, 1) at `p` (meters, stone frame).
    pub fn u(&self, p: DVec3) -> f64 {
        match &self.kind {
            Kind::Cellular {
                inv_grain,
                warp,
                spread,
            } => {
                let mut q = p * *inv_grain;
                if *warp > 0.0 {
                    let w = q * 0.5;
                    q += *warp * self.noise3(w);
                }
                unit(hash_cell(self.seed, self.nearest_cell(q, *spread), VALUE))
            }
            _ => self.equalize(self.field(p)),
        }
    }

    /// F(v): the share of the calibration samples below v, interpolated
    /// linearly between them, in (0, 1).
    fn equalize(&self, v: f64) -> f64 {
        let t = &self.table;
        let n = t.len() as f64;
        let i = t.partition_point(|&x| x < v);
        if i == 0 {
            return 0.25 / n;
        }
        if i == t.len() {
            return 1.0 - 0.25 / n;
        }
        let (a, b) = (t[i - 1], t[i]);
        let f = if b > a { (v - a) / (b - a) } else { 0.5 };
        (i as f64 - 0.5 + f) / n
    }

    /// The field v at p (see the module documentation).
    fn field(&self, p: DVec3) -> f64 {
        match &self.kind {
            Kind::Cellular { .. } => 0.0,
            Kind::Marble(m) => self.marble(m, p),
            Kind::Beds(b) => self.sandstone(b, p),
            Kind::Seams(s) => self.limestone(s, p),
        }
    }

    fn marble(&self, m: &Marble, p: DVec3) -> f64 {
        let inv_l = 1.0 / m.scale;
        let pw = p + (0.8 * m.warp * m.scale) * self.noise3(p * (0.5 * inv_l));
        let qw = pw * inv_l;
        let s =
            pw.dot(m.frame.n) * m.inv_spacing + 2.0 * m.turbulence * self.fbm(qw + O4, m.octaves);
        let k = s.round();
        let d = (s - k).abs();
        let ki = k as i64;
        let strength = hash_index(self.seed, ki, VEIN).powf(1.5);
        let fade = smoothstep(
            -0.2,
            0.3,
            self.noise(qw * 1.3 + DVec3::splat(k * 1.618_034) + O5),
        );
        let width = m.width * (1.2 * self.noise(qw * 2.0 + O6)).exp();
        let vein = strength * fade * gaussian(d / width);
        let a = m.frame.local(pw, 3.0) * (2.0 * inv_l);
        let veinlet_fade = smoothstep(0.0, 0.3, self.noise(qw * 0.9 + O7));
        let veinlet = m.veinlets * veinlet_fade * gaussian(self.fbm(a + O7, 2) / 0.02);
        let c = 0.5 + self.fbm(m.frame.local(pw, 3.0) * inv_l + O8, 4);
        vein.max(veinlet) + m.cloud * c + 0.015 * hash_point(self.seed, p, 1.0 / 0.0007, GRAIN)
    }

    fn sandstone(&self, b: &Beds, p: DVec3) -> f64 {
        let h =
            p.dot(b.frame.n) + 2.0 * b.undulation * self.fbm(p * b.inv_undulation_scale + O1, 3);
        let (k, base, t) = b.seq.locate(h);
        let xi = ((h - base) / t).clamp(0.0, 1.0);
        let bed = &b.beds[k];
        let l = p.dot(bed.lamina_normal) * bed.inv_lamina
            + 0.6 * self.noise(p * (0.25 * bed.inv_lamina) + O2);
        let lamina = 0.5 * (std::f64::consts::TAU * l).sin();
        let speckle = hash_point(self.seed, p, b.inv_grain, GRAIN) - 0.5;
        bed.value + bed.contrast * lamina + bed.grading * (xi - 0.5) + b.speckle * speckle
    }

    fn limestone(&self, s: &Seams, p: DVec3) -> f64 {
        let h = p.dot(s.frame.n);
        let (k, base, t) = s.seq.locate(h);
        let q = s.frame.local(p, 0.0) * s.inv_seam_scale;
        let seam = |j: usize, at: f64| {
            let (strength, width) = s.seams[j % s.seams.len()];
            let o = DVec3::new(j as f64 * 3.7, j as f64 * 1.3, 0.0);
            let teeth = s.amplitude * self.ridged(q + o, 3);
            // Stylolites die out and start again along the bedding.
            let fade = smoothstep(-0.25, 0.15, self.noise(q * 0.125 + o + O4));
            strength * fade * gaussian((h - at - teeth) / width)
        };
        let sv = seam(k, base).max(seam(k + 1, base + t));
        let fv = self.fossil(s, p);
        if sv > 0.1 && sv >= fv {
            2.0 + sv
        } else if fv > 0.1 {
            1.0 + fv
        } else {
            // Micrite crystals are microns: no grain speckle.
            0.5 * (0.5 + self.fbm(s.frame.local(p, 4.0) * (1.0 / 0.05) + O3, 4))
        }
    }

    /// The largest shell value of the fossils in the 27 cells around p.
    fn fossil(&self, s: &Seams, p: DVec3) -> f64 {
        if s.fossil_size <= 0.0 || s.fossils <= 0.0 {
            return 0.0;
        }
        let q = p / s.fossil_cell;
        let base = q.floor();
        let mut best = 0.0f64;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let c = [base.x as i64 + dx, base.y as i64 + dy, base.z as i64 + dz];
                    let h = |salt| unit(hash_cell(self.seed, c, FOSSIL ^ salt));
                    if h(0) >= s.fossils {
                        continue;
                    }
                    let centre =
                        DVec3::new(c[0] as f64 + h(1), c[1] as f64 + h(2), c[2] as f64 + h(3))
                            * s.fossil_cell;
                    let r = s.fossil_size * (0.5 + h(4));
                    // Shells lie flat on the bedding: a third as tall along n.
                    let x = s.frame.local(p - centre, 3.0);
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

    fn noise(&self, q: DVec3) -> f64 {
        self.perlin.get(q.to_array())
    }

    fn noise3(&self, q: DVec3) -> DVec3 {
        DVec3::new(self.noise(q + O1), self.noise(q + O2), self.noise(q + O3))
    }

    /// `fbm_k(q) = Σ_{o<k} N(2^o q) / 2^o`, divided by `Σ 2^-o`.
    fn fbm(&self, q: DVec3, octaves: u32) -> f64 {
        self.fractal(q, octaves, |n| n)
    }

    /// Ridged turbulence `Σ (1 - |N|)² / 2^o / Σ 2^-o`, minus its mean of about
    /// 0.6: the toothed profile of a stylolite.
    fn ridged(&self, q: DVec3, octaves: u32) -> f64 {
        self.fractal(q, octaves, |n| (1.0 - 2.0 * n.abs()).powi(2)) - 0.6
    }

    fn fractal(&self, q: DVec3, octaves: u32, g: impl Fn(f64) -> f64) -> f64 {
        let (mut sum, mut norm, mut f) = (0.0, 0.0, 1.0);
        for _ in 0..octaves {
            sum += g(self.noise(q * f)) / f;
            norm += 1.0 / f;
            f *= 2.0;
        }
        sum / norm
    }

    /// The cell whose feature point is nearest to q (grid units) in the power
    /// distance `|q - c|² - w`, w in [0, spread]. Every point outside the cells
    /// within r of q's cell is at least `r + margin` away, so the (2r + 1)³ cells
    /// settle it when the best power found is below `(r + margin)² - spread`;
    /// r = 3 always does for spread ≤ 4 (the own cell's point is within √3, so
    /// the best power is below 3, and `3² - 4 > 3`). Ties go to q's own cell,
    /// then to the first cell in x, y, z order, so the answer is deterministic.
    fn nearest_cell(&self, q: DVec3, spread: f64) -> [i64; 3] {
        let base = q.floor();
        let f = q - base;
        let margin = f.min(DVec3::ONE - f).min_element();
        for r in 1..3 {
            let (d2, cell) = self.nearest_in(q, r, spread);
            let reach = r as f64 + margin;
            if d2 <= reach * reach - spread {
                return cell;
            }
        }
        self.nearest_in(q, 3, spread).1
    }

    /// The power of cell c's feature point at q.
    fn power(&self, q: DVec3, c: [i64; 3], spread: f64) -> f64 {
        let f = DVec3::new(
            c[0] as f64 + unit(hash_cell(self.seed, c, POINT_X)),
            c[1] as f64 + unit(hash_cell(self.seed, c, POINT_Y)),
            c[2] as f64 + unit(hash_cell(self.seed, c, POINT_Z)),
        );
        let mut d2 = f.distance_squared(q);
        if spread > 0.0 {
            d2 -= spread * unit(hash_cell(self.seed, c, WEIGHT)).powi(4);
        }
        d2
    }

    /// The least power over the cells within r of q's cell: q's own cell first,
    /// then the others in x, y, z order (ties keep the earlier), skipping a cell
    /// when even a point at its nearest corner with the largest weight could not
    /// beat the best so far.
    fn nearest_in(&self, q: DVec3, r: i64, spread: f64) -> (f64, [i64; 3]) {
        let base = q.floor();
        let f = q - base;
        let (bx, by, bz) = (base.x as i64, base.y as i64, base.z as i64);
        let own = [bx, by, bz];
        let mut best = (self.power(q, own, spread), own);
        // Distance from q to the slab of cells at offset d along one axis.
        let gap = |d: i64, f: f64| match d {
            0 => 0.0,
            d if d > 0 => (d - 1) as f64 + (1.0 - f),
            d => (-d - 1) as f64 + f,
        };
        for dz in -r..=r {
            let gz = gap(dz, f.z);
            for dy in -r..=r {
                let gy = gap(dy, f.y);
                for dx in -r..=r {
                    if dx == 0 && dy == 0 && dz == 0 {
                        continue;
                    }
                    let gx = gap(dx, f.x);
                    if gx * gx + gy * gy + gz * gz - spread >= best.0 {
                        continue;
                    }
                    let c = [bx + dx, by + dy, bz + dz];
                    let d2 = self.power(q, c, spread);
                    if d2 < best.0 {
                        best = (d2, c);
                    }
                }
            }
        }
        best
    }
}

impl Marble {
    fn new(m: &MarbleSpec) -> Marble {
        Marble {
            frame: Frame::new(m.normal),
            inv_spacing: 1.0 / m.spacing,
            turbulence: m.turbulence,
            scale: m.turbulence_scale,
            octaves: m.octaves,
            warp: m.warp,
            width: m.vein_width,
            veinlets: m.veinlets,
            cloud: m.cloud,
        }
    }
}

impl Beds {
    fn new(s: &SandstoneSpec, seed: u64) -> Beds {
        let frame = Frame::new(s.normal);
        let seq = Sequence::new(seed, BED, s.spacing, s.thickness_cv);
        let beds = (0..SEQUENCE_LEN as i64)
            .map(|k| {
                let h = |salt: u64| hash_index(seed, k, BED ^ (salt << 8));
                let cross = h(1) < s.cross_bedded;
                let (lamina_normal, contrast) = if cross {
                    let dip = (0.4 + 0.6 * h(2)) * s.foreset_dip.to_radians();
                    let az = std::f64::consts::TAU * h(3);
                    let tilt = frame.e1 * az.cos() + frame.e2 * az.sin();
                    (frame.n * dip.cos() + tilt * dip.sin(), 0.2 + 0.25 * h(4))
                } else {
                    (frame.n, 0.08 + 0.12 * h(4))
                };
                Bed {
                    value: h(0),
                    lamina_normal,
                    inv_lamina: 1.0 / (s.lamina * (0.6 + h(5))),
                    contrast,
                    grading: 2.0 * s.grading * (h(6) - 0.5),
                }
            })
            .collect();
        Beds {
            frame,
            seq,
            beds,
            undulation: s.undulation,
            inv_undulation_scale: 1.0 / s.undulation_scale,
            inv_grain: 1.0 / s.grain,
            speckle: s.speckle,
        }
    }
}

impl Seams {
    fn new(l: &LimestoneSpec, seed: u64) -> Seams {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pruned search finds the same feature point as searching the 729
    /// cells around the point, with and without weights.
    #[test]
    fn cellular_search_is_exact() {
        for spread in [0.0, 0.5, 0.9, 2.5, 4.0] {
            let p = Pattern::new(
                &PatternSpec::Granite {
                    grain: 1.0,
                    warp: 0.0,
                    size_spread: spread,
                },
                7,
            );
            for i in 0..5000 {
                let q = DVec3::new(
                    unit(mix64(i * 3)) * 10.0 - 5.0,
                    unit(mix64(i * 3 + 1)) * 10.0 - 5.0,
                    unit(mix64(i * 3 + 2)) * 10.0 - 5.0,
                );
                assert_eq!(
                    p.nearest_cell(q, spread),
                    p.nearest_in(q, 4, spread).1,
                    "at {q}, spread {spread}"
                );
            }
        }
    }

    #[test]
    fn u_is_in_the_unit_interval() {
        for (name, _) in super::super::PRESETS {
            let spec = super::super::StoneSpec::preset(name).unwrap();
            let p = Pattern::new(&spec.pattern, 1);
            for i in 0..1000u64 {
                let x = DVec3::new(unit(mix64(i)), unit(mix64(i + 7)), -unit(mix64(i + 9)));
                let u = p.u(x);
                assert!((0.0..1.0).contains(&u), "{name}: {u}");
            }
        }
    }

    /// Layers of the sequence are found where their tops say, in any period.
    #[test]
    fn sequence_locates_layers() {
        let s = Sequence::new(3, BED, 0.1, 0.6);
        for i in 0..2000 {
            let h = (unit(mix64(i)) - 0.5) * 3.0 * s.period;
            let (k, base, t) = s.locate(h);
            assert!(
                h >= base - 1e-9 && h < base + t + 1e-9,
                "{h} in {k}: {base} + {t}"
            );
            assert!((t - (s.tops[k] - if k == 0 { 0.0 } else { s.tops[k - 1] })).abs() < 1e-12);
        }
        let mean = s.period / SEQUENCE_LEN as f64;
        assert!((mean - 0.1).abs() < 0.01, "mean thickness {mean}");
    }

    /// In limestone the percentile cuts between the phases fall inside the
    /// features that carry them: more of the stone is seam (v ≥ 2) than the seam
    /// phase's share, and more is seam or shell (v ≥ 1) than both shares, so a
    /// shell is never drawn in seam color nor a mottle in shell color.
    #[test]
    fn limestone_features_hold_their_phases() {
        let spec = super::super::StoneSpec::preset("limestone").unwrap();
        let share = |name: &str| {
            spec.phases
                .iter()
                .find(|p| p.name == name)
                .map(|p| p.share)
                .unwrap()
        };
        let (seam, shell) = (share("stylolite_seam"), share("shell"));
        for seed in [1, 2, 3] {
            let p = Pattern::new(&spec.pattern, seed);
            let above =
                |v: f64| p.table.iter().filter(|&&x| x >= v).count() as f64 / p.table.len() as f64;
            let (s2, s1) = (above(2.0), above(1.0));
            println!(
                "seed {seed}: seams {s2:.4} (share {seam}), seams and shells {s1:.4} (shares {})",
                seam + shell
            );
            assert!(s2 > seam, "seams fill {s2}, less than their share {seam}");
            assert!(
                s1 > seam + shell,
                "seams and shells fill {s1}, less than {}",
                seam + shell
            );
        }
    }
}
