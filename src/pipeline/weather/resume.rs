//! What a checkpoint records of its job, and the refusal of a checkpoint
//! made by another job.
//!
//! The simulation's setup key ([`crate::sim::Simulation::key`]) tells that
//! a checkpoint's setup differs, not how. So the job writes, with each
//! checkpoint, the options its simulation is made from as the command line
//! gives them, one `OPTION VALUE` per line ([`job_text`]); a resume whose
//! setup does not match compares them with its own and names each option
//! that differs, with both values ([`OptionError::ResumeMismatch`]).

use super::{Job, OptionError, WeatherJobError};
use crate::num::exact;
use crate::sim::checkpoint::{self, CheckpointError};
use crate::sim::{SimError, Simulation};
use std::path::Path;

/// The options of `job` its simulation is made from, in the command
/// line's words: `(option, value)`, the value `None` for an option not
/// given (a default that the command line writes as nothing) and `""` for
/// a flag given without a value. Numbers are written to read back exactly
/// ([`exact`]), so that two different values never print alike.
fn options(job: &Job) -> Vec<(&'static str, Option<String>)> {
    let gains: Vec<String> = job
        .gains
        .named()
        .iter()
        .filter(|(_, g)| *g != 1.0)
        .map(|(name, g)| format!("{name}={}", exact(*g)))
        .collect();
    vec![
        ("--stone", Some(job.stone.clone())),
        ("--environment", Some(job.environment.name().to_string())),
        ("--intensity", Some(exact(job.intensity))),
        ("--gain", (!gains.is_empty()).then(|| gains.join(","))),
        (
            "--stepping",
            (job.stepping != super::defaults::STEPPING).then(|| job.stepping.name().into()),
        ),
        ("--substeps", job.substeps.map(|n| n.to_string())),
        (
            "--rain-dir",
            job.rain_dir.map(|d| d.to_array().map(exact).join(",")),
        ),
        ("--seed", Some(job.seed.to_string())),
        ("--slabs", Some(job.slabs.to_string())),
        ("--coverage", job.coverage.map(exact)),
        (
            "--depth",
            (job.depth != super::defaults::DEPTH).then(|| job.depth.to_string()),
        ),
        ("--resolution", Some(job.resolution[0].to_string())),
        ("--normal-resolution", Some(job.resolution[1].to_string())),
        ("--use-mesh-maps", job.use_mesh_maps.then(String::new)),
        ("rays", Some(job.rays.to_string())),
    ]
}

/// The job text a checkpoint of `job` carries: [`options`], one given
/// option a line, `OPTION VALUE` (or `OPTION` for a flag).
pub(crate) fn job_text(job: &Job) -> String {
    options(job)
        .into_iter()
        .filter_map(|(option, value)| value.map(|v| line(option, &v)))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `OPTION VALUE`, or `OPTION` alone for a flag without a value.
fn line(option: &str, value: &str) -> String {
    if value.is_empty() {
        option.to_string()
    } else {
        format!("{option} {value}")
    }
}

/// The options whose values differ between a checkpoint's job text
/// `stored` and `job`: each as the checkpoint had it and as the job has
/// it (`no OPTION` where one side does not give it).
fn differences(stored: &str, job: &Job) -> Vec<(String, String)> {
    let there: Vec<(&str, &str)> = stored
        .lines()
        .map(|l| l.split_once(' ').unwrap_or((l, "")))
        .collect();
    options(job)
        .into_iter()
        .filter_map(|(option, here)| {
            let was = there.iter().find(|(o, _)| *o == option).map(|(_, v)| *v);
            let show = |v: Option<&str>| match v {
                Some(v) => line(option, v),
                None => format!("no {option}"),
            };
            (was != here.as_deref()).then(|| (show(was), show(here.as_deref())))
        })
        .collect()
}

/// Restores `sim` from the checkpoint bytes `bytes` of `path`, refusing a
/// checkpoint of another setup by the options that differ and one past
/// the job's `total` steps by its simulated years.
pub(super) fn resume(
    sim: &mut Simulation,
    job: &Job,
    path: &Path,
    bytes: &[u8],
    total: u64,
) -> Result<(), WeatherJobError> {
    if let Err(source) = sim.resume(bytes) {
        let other_setup = matches!(
            source,
            SimError::Checkpoint(CheckpointError::Key | CheckpointError::Shape { .. })
        );
        // A version 1 checkpoint carries no job text: its own message.
        let stored = checkpoint::job_text(bytes).unwrap_or_default();
        if other_setup && !stored.is_empty() {
            return Err(OptionError::ResumeMismatch {
                path: path.to_path_buf(),
                differences: differences(&stored, job),
            }
            .into());
        }
        return Err(WeatherJobError::Sim {
            path: path.to_path_buf(),
            source,
        });
    }
    if sim.state.step > total {
        return Err(OptionError::ResumePastEnd {
            path: path.to_path_buf(),
            at: sim.state.step as f64 / sim.params.steps_per_year() as f64,
            years: job.years,
        }
        .into());
    }
    Ok(())
}

/// Refuses, from its header alone and before the job's setup, a checkpoint
/// whose job text names other options than `job`'s, and one made past the
/// job's `--years`. (A checkpoint of the same options but another mesh or
/// stone file is refused once the setup's key is known, by [`resume`].)
pub(super) fn check_early(job: &Job, path: &Path, bytes: &[u8]) -> Result<(), WeatherJobError> {
    let refuse = |source| WeatherJobError::Sim {
        path: path.to_path_buf(),
        source: SimError::Checkpoint(source),
    };
    let stored = checkpoint::job_text(bytes).map_err(refuse)?;
    if !stored.is_empty() {
        let differences = differences(&stored, job);
        if !differences.is_empty() {
            return Err(OptionError::ResumeMismatch {
                path: path.to_path_buf(),
                differences,
            }
            .into());
        }
    }
    let per_year = crate::sim::Params::new(job.environment).steps_per_year() as f64;
    let step = checkpoint::step(bytes).map_err(refuse)?;
    if step as f64 > (job.years.max(0.0) * per_year).round() {
        return Err(OptionError::ResumePastEnd {
            path: path.to_path_buf(),
            at: step as f64 / per_year,
            years: job.years,
        }
        .into());
    }
    Ok(())
}

/// What [`OptionError::ResumeMismatch`] says after `--resume PATH: `.
pub(super) fn mismatch(differences: &[(String, String)]) -> String {
    if differences.is_empty() {
        return "the checkpoint was made with the same options but another mesh or stone \
                (the mesh, or the contents of the stone file, differ)"
            .into();
    }
    let (there, here): (Vec<&str>, Vec<&str>) = differences
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .unzip();
    format!(
        "the checkpoint was made with {}; this run has {}",
        listed(&there),
        listed(&here)
    )
}

/// `a`, `a and b`, `a, b and c`.
fn listed(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => one.to_string(),
        [head @ .., last] => format!("{} and {last}", head.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn job() -> Job {
        Job::new(PathBuf::from("tp.obj"), PathBuf::from("out"))
    }

    #[test]
    fn the_job_text_lists_the_options_given() {
        let mut j = job();
        j.rain_dir = Some(glam::DVec3::new(1.0, 0.0, -0.5));
        j.gains.erosion = 3.0;
        j.use_mesh_maps = true;
        j.stepping = crate::sim::Stepping::Implicit;
        j.substeps = Some(3);
        j.depth = crate::slab::cage::Length::Fraction(0.06);
        let text = job_text(&j);
        for want in [
            "--intensity 1",
            "--rain-dir 1,0,-0.5",
            "--gain erosion=3",
            "--stepping implicit",
            "--substeps 3",
            "--depth 6%",
            "--seed 1",
            "--use-mesh-maps",
        ] {
            assert!(text.lines().any(|l| l == want), "{want} in {text}");
        }
        assert!(!text.contains("--coverage"), "{text}");
        for default in ["--stepping", "--depth"] {
            assert!(
                !job_text(&job()).contains(default),
                "the default {default} is not written"
            );
        }
        assert!(differences(&text, &j).is_empty());
    }

    #[test]
    fn the_differences_name_each_option_with_both_values() {
        let mut made = job();
        made.intensity = 2.0;
        made.rain_dir = Some(glam::DVec3::new(1.0, 0.0, 0.0));
        let stored = job_text(&made);
        let d = differences(&stored, &job());
        assert_eq!(
            d,
            vec![
                ("--intensity 2".to_string(), "--intensity 1".to_string()),
                ("--rain-dir 1,0,0".to_string(), "no --rain-dir".to_string()),
            ]
        );
        assert_eq!(
            mismatch(&d),
            "the checkpoint was made with --intensity 2 and --rain-dir 1,0,0; \
             this run has --intensity 1 and no --rain-dir"
        );
        // Values that print alike at six digits still differ.
        let mut near = job();
        near.intensity = 1.0000001;
        assert_eq!(
            differences(&job_text(&near), &job()),
            vec![(
                "--intensity 1.0000001".to_string(),
                "--intensity 1".to_string()
            )]
        );
    }
}
