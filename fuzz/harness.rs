//! One entry per reader for the fuzz targets (fuzz/fuzz_targets/) and the
//! corpus regression test (tests/fuzz_corpus.rs): the bytes are written to a
//! file of the reader's extension in `dir` and read as the command line would
//! read them. `Ok` when the file was read, `Err(message)` when refused.

use std::path::{Path, PathBuf};

/// The readers, each with the extension its input gets.
pub const TARGETS: [&str; 7] = ["obj", "ply", "gltf", "usd", "vdb", "exr", "stone"];

/// The extension `data` is read under for `target` (glTF and USD choose
/// theirs from the file's first bytes, as their readers allow).
pub fn extension(target: &str, data: &[u8]) -> &'static str {
    match target {
        "gltf" if data.starts_with(b"glTF") => "glb",
        "gltf" => "gltf",
        "usd" if data.starts_with(b"PXR-USDC") => "usdc",
        "usd" if data.starts_with(b"PK\x03\x04") => "usdz",
        "usd" => "usda",
        "obj" => "obj",
        "ply" => "ply",
        "vdb" => "vdb",
        "exr" => "exr",
        _ => "toml",
    }
}

/// Writes `data` to `dir/input.EXT` and reads it with `target`'s reader.
pub fn read(target: &str, data: &[u8], dir: &Path) -> Result<PathBuf, String> {
    let path = dir.join(format!("input.{}", extension(target, data)));
    std::fs::write(&path, data).map_err(|e| format!("cannot write the input: {e}"))?;
    match target {
        "vdb" => stoneweather::io::vdb::read_vdb(&path)
            .map(|grids| grids.len())
            .map_err(|e| e.to_string())?,
        "exr" => stoneweather::io::exr::read_lat_long(&path)
            .map(|env| env.texels.len())
            .map_err(|e| e.to_string())?,
        "stone" => stone(data, &path)?,
        _ => stoneweather::io::read_mesh(&path)
            .map(|mesh| mesh.triangles.len())
            .map_err(|e| e.to_string())?,
    };
    Ok(path)
}

/// A stone file is parsed, and a stone that passes is built and sampled.
fn stone(data: &[u8], path: &Path) -> Result<usize, String> {
    let text = std::str::from_utf8(data).map_err(|e| format!("{}: {e}", path.display()))?;
    let label = path.display().to_string();
    let spec =
        stoneweather::quarry::StoneSpec::from_toml(text, &label).map_err(|e| e.to_string())?;
    let stone = stoneweather::quarry::Stone::new(&spec, 7);
    let mut finite = 0;
    for p in [[0.0, 0.0, 0.0], [0.37, 1.2, -0.5], [1e6, -1e6, 3e5]] {
        let s = stone.sample(glam::DVec3::from_array(p));
        if s.porosity.is_finite() {
            finite += 1;
        }
    }
    Ok(finite)
}
