//! Checkpoints: the whole [`State`] as bytes, so a run can stop and resume
//! with the same result as one that never stopped.
//! Pure: [`crate::pipeline::weather`] reads and writes the files.
//!
//! # Format (little-endian)
//!
//! | bytes | field |
//! |---|---|
//! | 8 | magic `SWCKPT\0\0` |
//! | 4 | version ([`VERSION`]) |
//! | 4 | species count S |
//! | 8 | voxel count N |
//! | 8 | setup key (hash of the lattice, medium, parameters and seed) |
//! | 4 | length L of the job text (version 2; absent in version 1) |
//! | L | the job text, UTF-8 (version 2) |
//! | 8 | step |
//! | 8 × 5 | eroded volume; water inflow, evaporation, front uptake, dried |
//! | 8 × 3S | removed, brought, washed per species |
//! | N | wet flags |
//! | 8 × N × 7 | density, pressure, front, mean water, decay, owed, (reserved 0) |
//! | 8 × N × S × 3 | solid, dissolved, crust |
//! | 8 | FNV-1a 64 of everything before |
//!
//! The job text is the caller's record of the options the simulation was
//! made with (the weather job writes one `OPTION VALUE` per line): the key
//! only says that a setup differs, the text lets a refusal say which
//! option does ([`job_text`]). Version 1 files, without it, are read too.
//!
//! On reading, the magic, version, counts and setup key must match the
//! simulation being resumed and the length must be exactly what they imply
//! before anything is allocated; the checksum must match.

use super::state::{State, WaterBalance};

pub const MAGIC: &[u8; 8] = b"SWCKPT\0\0";
/// The version written; [`decode`] reads this one and version 1.
pub const VERSION: u32 = 2;
/// The longest job text a checkpoint may carry.
pub const MAX_JOB_TEXT: usize = 1 << 16;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CheckpointError {
    #[error("not a stoneweather checkpoint (bad magic)")]
    Magic,
    #[error("checkpoint version {0} (this build reads versions 1 to {VERSION})")]
    Version(u32),
    #[error("checkpoint is for another run: {count} voxels and {species} species, this run has {expected_count} and {expected_species}")]
    Shape {
        count: u64,
        species: usize,
        expected_count: usize,
        expected_species: usize,
    },
    #[error("checkpoint is for another run: made with another mesh, stone, environment, intensity, gains, rain direction, resolution or seed")]
    Key,
    #[error("checkpoint's job text is {0} bytes or not UTF-8 (at most {MAX_JOB_TEXT})")]
    JobText(usize),
    #[error("checkpoint is {got} bytes, expected {expected}")]
    Length { got: usize, expected: usize },
    #[error("checkpoint checksum does not match (corrupt file)")]
    Checksum,
}

pub use crate::hash::fnv1a;

/// The bytes before the job text: magic, version, counts and key.
const PREFIX: usize = 8 + 4 + 4 + 8 + 8;
/// The fixed header of version 1: the prefix, the step and five totals.
const HEADER: usize = PREFIX + 8 + 8 * 5;

/// The length of a checkpoint of `n` voxels and `s` species whose job
/// block (its length field and text, none in version 1) takes `job` bytes.
fn expected_len(n: usize, s: usize, job: usize) -> Option<usize> {
    let per = n.checked_mul(8 * 7 + 1)?;
    let pools = n.checked_mul(s)?.checked_mul(8 * 3)?;
    HEADER
        .checked_add(job)?
        .checked_add(8 * 3 * s)?
        .checked_add(per)?
        .checked_add(pools)?
        .checked_add(8)
}

/// The state as checkpoint bytes, with `job`, the text recording the
/// options it was made with (cut at [`MAX_JOB_TEXT`] bytes, on a
/// character boundary).
pub fn encode(state: &State, species: usize, key: u64, job: &str) -> Vec<u8> {
    let mut end = job.len().min(MAX_JOB_TEXT);
    while !job.is_char_boundary(end) {
        end -= 1;
    }
    let job = &job.as_bytes()[..end];
    let n = state.density.len();
    let mut out = Vec::with_capacity(expected_len(n, species, 4 + job.len()).unwrap_or(0));
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(species as u32).to_le_bytes());
    out.extend_from_slice(&(n as u64).to_le_bytes());
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&(job.len() as u32).to_le_bytes());
    out.extend_from_slice(job);
    out.extend_from_slice(&state.step.to_le_bytes());
    let w = &state.water;
    for v in [
        state.eroded_volume,
        w.inflow,
        w.evaporation,
        w.front_uptake,
        w.dried,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let put = |out: &mut Vec<u8>, v: &[f64]| {
        for x in v {
            out.extend_from_slice(&x.to_le_bytes());
        }
    };
    put(&mut out, &state.removed);
    put(&mut out, &state.brought);
    put(&mut out, &state.washed);
    out.extend_from_slice(&state.wet);
    for f in [
        &state.density,
        &state.pressure,
        &state.front,
        &state.mean_water,
        &state.decay,
        &state.owed,
    ] {
        put(&mut out, f);
    }
    put(&mut out, &vec![0.0; n]);
    put(&mut out, &state.solid);
    put(&mut out, &state.dissolved);
    put(&mut out, &state.crust);
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> &[u8] {
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        s
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().unwrap_or([0; 4]))
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take(8).try_into().unwrap_or([0; 8]))
    }
    fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
    fn f64s(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.f64()).collect()
    }
}

/// The job text of checkpoint `bytes` (empty for version 1), read from
/// its header alone, so that a caller refused a checkpoint for another
/// setup can say which options differ.
pub fn job_text(bytes: &[u8]) -> Result<String, CheckpointError> {
    if bytes.len() < HEADER + 8 || &bytes[..8] != MAGIC {
        return Err(CheckpointError::Magic);
    }
    let mut r = Reader { bytes, at: 8 };
    match r.u32() {
        1 => Ok(String::new()),
        2 => {
            r.at = PREFIX;
            let len = r.u32() as usize;
            let text = bytes
                .get(PREFIX + 4..PREFIX + 4 + len)
                .filter(|_| len <= MAX_JOB_TEXT)
                .and_then(|t| std::str::from_utf8(t).ok())
                .ok_or(CheckpointError::JobText(len))?;
            Ok(text.to_string())
        }
        version => Err(CheckpointError::Version(version)),
    }
}

/// The step checkpoint `bytes` was made at, read from its header alone
/// (so that a job can refuse a checkpoint past its end before its setup).
pub fn step(bytes: &[u8]) -> Result<u64, CheckpointError> {
    let job = job_text(bytes)?;
    let at = match job.is_empty() && bytes.get(8..12) == Some(&1u32.to_le_bytes()[..]) {
        true => PREFIX,
        false => PREFIX + 4 + job.len(),
    };
    bytes
        .get(at..at + 8)
        .and_then(|b| b.try_into().ok())
        .map(u64::from_le_bytes)
        .ok_or(CheckpointError::Magic)
}

/// Reads a checkpoint for a simulation of `n` voxels, `species` species and
/// setup `key`.
pub fn decode(bytes: &[u8], n: usize, species: usize, key: u64) -> Result<State, CheckpointError> {
    let job = job_text(bytes)?.len();
    let mut r = Reader { bytes, at: 8 };
    let version = r.u32();
    let s = r.u32() as usize;
    let count = r.u64();
    if s != species || count != n as u64 {
        return Err(CheckpointError::Shape {
            count,
            species: s,
            expected_count: n,
            expected_species: species,
        });
    }
    if r.u64() != key {
        return Err(CheckpointError::Key);
    }
    let job_block = if version >= 2 { 4 + job } else { 0 };
    r.at += job_block;
    let expected = expected_len(n, species, job_block).unwrap_or(usize::MAX);
    if bytes.len() != expected {
        return Err(CheckpointError::Length {
            got: bytes.len(),
            expected,
        });
    }
    let body = &bytes[..bytes.len() - 8];
    let sum = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().unwrap_or([0; 8]));
    if fnv1a(body) != sum {
        return Err(CheckpointError::Checksum);
    }
    let step = r.u64();
    let eroded_volume = r.f64();
    let water = WaterBalance {
        inflow: r.f64(),
        evaporation: r.f64(),
        front_uptake: r.f64(),
        dried: r.f64(),
    };
    let removed = r.f64s(species);
    let brought = r.f64s(species);
    let washed = r.f64s(species);
    let wet = r.take(n).to_vec();
    let density = r.f64s(n);
    let pressure = r.f64s(n);
    let front = r.f64s(n);
    let mean_water = r.f64s(n);
    let decay = r.f64s(n);
    let owed = r.f64s(n);
    let _reserved = r.f64s(n);
    let solid = r.f64s(n * species);
    let dissolved = r.f64s(n * species);
    let crust = r.f64s(n * species);
    Ok(State {
        step,
        density,
        pressure,
        wet,
        front,
        solid,
        dissolved,
        crust,
        mean_water,
        decay,
        owed,
        removed,
        brought,
        washed,
        eroded_volume,
        water,
    })
}
