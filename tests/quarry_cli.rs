//! `stoneweather quarry --slice`: PNGs that Pillow and OpenImageIO open, bands
//! where the beds are.

mod common;

use common::*;
use serde_json::Value;

fn png_report(path: &std::path::Path) -> Value {
    serde_json::from_str(&run_python(
        &tools_python(),
        &script("png_bands.py"),
        &[&path],
    ))
    .unwrap()
}

#[test]
fn sandstone_slice_opens_in_pillow_with_horizontal_beds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("slice.png");
    // Beds are normal to y, so a z slice (x across, y up) shows horizontal bands.
    let r = stoneweather(&[
        &"quarry",
        &"--stone",
        &"sandstone",
        &"--slice",
        &"z=0.3",
        &"-o",
        &out,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v = png_report(&out);
    assert_eq!(v["size"], serde_json::json!([512, 512]));
    assert_eq!(v["mode"], "RGB");
    assert_eq!(v["format"], "PNG");
    let (rows, cols) = (
        v["row_spread"].as_f64().unwrap(),
        v["col_spread"].as_f64().unwrap(),
    );
    assert!(rows > 3.0 * cols, "beds run across: {v}");
    // The same seed gives the same bytes; another seed another stone.
    let again = dir.path().join("again.png");
    let other = dir.path().join("other.png");
    for (p, seed) in [(&again, "1"), (&other, "2")] {
        let r = stoneweather(&[
            &"quarry",
            &"--stone",
            &"sandstone",
            &"--slice",
            &"z=0.3",
            &"--seed",
            &seed,
            &"-o",
            p,
        ]);
        assert!(r.status.success());
    }
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    assert_ne!(std::fs::read(&out).unwrap(), std::fs::read(&other).unwrap());
}

#[test]
fn a_user_stone_file_works_and_a_bad_one_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo().join("fixtures/stones/granite.toml")).unwrap();
    let good = dir.path().join("coarse.toml");
    std::fs::write(&good, text.replace("grain = 0.008", "grain = 0.05")).unwrap();
    let out = dir.path().join("coarse.png");
    let r = stoneweather(&[
        &"quarry", &"--stone", &good, &"--slice", &"x=0.5", &"-o", &out,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        png_report(&out)["distinct"].as_u64().unwrap() >= 4,
        "four grain types show"
    );

    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text.replace("share = 0.3\n", "share = 0.4\n")).unwrap();
    let out = dir.path().join("bad.png");
    let r = stoneweather(&[&"quarry", &"--stone", &bad, &"-o", &out]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1));
    assert!(
        err.contains("bad.toml") && err.contains("shares sum to 1.1"),
        "{err}"
    );
    assert!(!out.exists());
    let r = stoneweather(&[
        &"quarry", &"--stone", &"granite", &"--slice", &"z=2", &"-o", &out,
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("[0, 1]"));
    assert!(!out.exists());
    // A grain the pattern cannot represent, and an output that is not PNG.
    let tiny = dir.path().join("tiny.toml");
    std::fs::write(&tiny, text.replace("grain = 0.008", "grain = 1e-30")).unwrap();
    let r = stoneweather(&[&"quarry", &"--stone", &tiny, &"-o", &out]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("tiny.toml")
            && err.contains("pattern.grain is 1e-30")
            && !err.contains("panicked"),
        "{err}"
    );
    let obj = dir.path().join("slice.obj");
    let r = stoneweather(&[&"quarry", &"--stone", &"granite", &"-o", &obj]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("expected a .png output"));
    assert!(!out.exists() && !obj.exists());
}

/// OpenImageIO's `iinfo` reads every preset's slice as a 512 × 512 8-bit RGB
/// PNG, and its statistics show a stone, not a flat color.
#[test]
fn slices_open_in_openimageio() {
    let dir = tempfile::tempdir().unwrap();
    for (stone, slice) in [
        ("granite", "x=0.5"),
        ("marble", "y=0.5"),
        ("sandstone", "z=0.5"),
        ("limestone", "z=0.25"),
    ] {
        let out = dir.path().join(format!("{stone}.png"));
        let r = stoneweather(&[
            &"quarry", &"--stone", &stone, &"--slice", &slice, &"-o", &out,
        ]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let info = std::process::Command::new("iinfo")
            .arg("--stats")
            .arg(&out)
            .output()
            .expect("iinfo runs (scripts/install-test-tools.sh installs openimageio-tools)");
        assert!(
            info.status.success(),
            "{}",
            String::from_utf8_lossy(&info.stderr)
        );
        let text = String::from_utf8_lossy(&info.stdout);
        assert!(
            text.contains("512 x  512, 3 channel, uint8 png"),
            "{stone}: {text}"
        );
        let dev: Vec<f64> = text
            .lines()
            .find_map(|l| l.trim().strip_prefix("Stats StdDev:"))
            .unwrap_or_else(|| panic!("{stone}: no StdDev in {text}"))
            .split_whitespace()
            .take(3)
            .map(|v| v.parse().unwrap())
            .collect();
        println!("{stone} {slice}: iinfo StdDev {dev:?} (of 255)");
        assert!(dev.iter().all(|&d| d > 2.0), "{stone}: flat slice {dev:?}");
    }
}

/// Every stone-file number the hardening review found to panic inside the
/// noise code (or to be accepted silently), given to `weather --stone`:
/// refused before any work, exit status 1, one line naming the file and the
/// field, within two seconds, nothing written.
#[test]
fn every_extreme_pattern_number_is_refused_by_weather_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = shared_mesh("teapot.obj");
    for (preset, field, value) in [
        ("granite", "grain", "1e-30"),
        ("granite", "grain", "1e300"),
        ("marble", "turbulence", "1e300"),
        ("marble", "turbulence", "1e20"),
        ("marble", "warp", "1e18"),
        ("marble", "spacing", "1e-19"),
        ("sandstone", "lamina", "1e-30"),
        ("sandstone", "spacing", "1e-30"),
        ("limestone", "seam_scale", "1e-30"),
        ("limestone", "fossil_size", "1e-30"),
    ] {
        let text =
            std::fs::read_to_string(repo().join(format!("fixtures/stones/{preset}.toml"))).unwrap();
        let edited: Vec<String> = text
            .lines()
            .map(|l| match l.split_once('=') {
                Some((key, _)) if key.trim() == field => format!("{field} = {value}"),
                _ => l.to_string(),
            })
            .collect();
        let stone = dir.path().join(format!("{preset}-{field}-{value}.toml"));
        std::fs::write(&stone, edited.join("\n")).unwrap();
        let out = dir.path().join("out");
        let start = std::time::Instant::now();
        let r = stoneweather(&[&"weather", &mesh, &"-o", &out, &"--stone", &stone]);
        let err = String::from_utf8_lossy(&r.stderr).into_owned();
        assert_eq!(r.status.code(), Some(1), "{field} = {value}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains(stone.file_name().unwrap().to_str().unwrap())
                && err.contains(&format!("pattern.{field} is"))
                && !err.contains("panicked"),
            "{field} = {value}: {err}"
        );
        assert!(
            start.elapsed().as_secs_f64() < 2.0,
            "{field} = {value}: {:?}",
            start.elapsed()
        );
        assert!(!out.exists());
    }
}
