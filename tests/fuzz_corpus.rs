//! The fuzz targets' corpus as a regression test: every file under
//! fuzz/corpus/<target>/ (the seeds, their deterministic mutations from
//! scripts/fuzz_corpus.py, and what fuzzing runs found) goes through the same
//! harness as `cargo fuzz run <target>`. None may panic; a refusal is one line
//! that names the file; the seeds themselves read.

#[path = "../fuzz/harness.rs"]
mod harness;

use std::path::Path;

fn corpus(target: &str) -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
}

#[test]
fn every_corpus_file_is_read_or_refused_by_name_without_a_panic() {
    let scratch = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for target in harness::TARGETS {
        let (mut read, mut refused) = (0, 0);
        for file in corpus(target) {
            let data = std::fs::read(&file).unwrap();
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            let outcome = std::panic::catch_unwind(|| harness::read(target, &data, scratch.path()));
            let seed = name.starts_with("s-");
            match outcome {
                Err(_) => failures.push(format!("{target}/{name}: panicked")),
                Ok(Ok(_)) => read += 1,
                Ok(Err(msg)) => {
                    refused += 1;
                    let input = format!("input.{}", harness::extension(target, &data));
                    if !msg.contains(&input) || msg.contains('\n') {
                        failures.push(format!(
                            "{target}/{name}: not one line naming the file: {msg}"
                        ));
                    }
                    if seed && name != "s-outside.gltf" {
                        failures.push(format!("{target}/{name}: a seed was refused: {msg}"));
                    }
                    if name == "s-outside.gltf" && !msg.contains("passwd") {
                        failures.push(format!(
                            "{target}/{name}: refused for another reason: {msg}"
                        ));
                    }
                }
            }
        }
        // Each reader both reads and refuses part of its corpus: a harness
        // that refused everything (or nothing) would test no reader.
        assert!(
            read > 0 && refused > 0,
            "{target}: {read} read, {refused} refused"
        );
        eprintln!("{target}: {read} read, {refused} refused");
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
