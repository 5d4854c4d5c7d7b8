//! OpenEXR through the `exr` crate: the renderer's frames out, lat-long
//! environment maps in.
//!
//! A frame is one scanline part, ZIP-compressed in blocks of 16 lines, with
//! its channels named as Nuke and OpenImageIO group them into layers:
//!
//! | layer | channels | type |
//! |---|---|---|
//! | beauty (Nuke's `rgba`) | `R G B A` | half |
//! | direct, indirect light | `direct.R G B`, `indirect.R G B` | half |
//! | albedo | `albedo.R G B` | half |
//! | normal (world space, unit) | `normal.X Y Z` | half |
//! | depth along the view axis, m | `depth.Z` | float |
//! | variance of each pixel's mean | `variance.R G B` | float |
//!
//! The beauty is written unprefixed because that is the layer both tools
//! show by default. Radiance beyond half's range (65504) makes that layer
//! float instead of clipping it. The header names the software, the samples
//! per pixel (`stoneweather:spp`) and, in its comments, the seed. The same
//! frame always gives the same bytes.

use crate::render::Frame;
use exr::prelude::*;
use std::path::{Path, PathBuf};

/// The largest environment map read, texels per side.
pub const MAX_ENV_SIDE: usize = 16_384;

/// Why an EXR could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum ExrError {
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: cannot encode the frame: {message}", path.display())]
    Encode { path: PathBuf, message: String },
    #[error("{}: not a readable OpenEXR image: {message}", path.display())]
    Read { path: PathBuf, message: String },
    #[error(
        "{}: header: data window {width} x {height} texels, expected 1 to {MAX_ENV_SIDE} per side",
        path.display()
    )]
    Size {
        path: PathBuf,
        width: usize,
        height: usize,
    },
    #[error("{}: texel ({x}, {y}): {} is not a finite non-negative radiance", path.display(), crate::num::Num(f64::from(*value)))]
    Texel {
        path: PathBuf,
        x: usize,
        y: usize,
        value: f32,
    },
}

/// A lat-long image: rows top first, linear RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct LatLong {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<[f32; 3]>,
}

/// Encodes `frame` as the bytes of an EXR file (see the module doc).
pub fn encode(frame: &Frame) -> std::result::Result<Vec<u8>, String> {
    let (w, h) = (frame.width, frame.height);
    if w == 0 || h == 0 {
        return Err(format!("the frame is {w} x {h} pixels"));
    }
    let mut channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    let rgb = ["R", "G", "B"];
    let beauty_float = frame
        .beauty
        .iter()
        .any(|p| p[..3].iter().any(|v| *v > f16::MAX.to_f32()));
    for (c, name) in rgb.iter().chain(["A"].iter()).enumerate() {
        let values = frame.beauty.iter().map(|p| p[c]);
        channels.push(channel(name, values, beauty_float));
    }
    for (layer, data) in [("direct", &frame.direct), ("indirect", &frame.indirect)] {
        let float = data
            .iter()
            .any(|p| p.iter().any(|v| *v > f16::MAX.to_f32()));
        for (c, name) in rgb.iter().enumerate() {
            let values = data.iter().map(|p| p[c]);
            channels.push(channel(&format!("{layer}.{name}"), values, float));
        }
    }
    for (c, name) in rgb.iter().enumerate() {
        channels.push(channel(
            &format!("albedo.{name}"),
            frame.albedo.iter().map(|p| p[c]),
            false,
        ));
        channels.push(channel(
            &format!("variance.{name}"),
            frame.variance.iter().map(|p| p[c]),
            true,
        ));
    }
    for (c, name) in ["X", "Y", "Z"].iter().enumerate() {
        channels.push(channel(
            &format!("normal.{name}"),
            frame.normal.iter().map(|p| p[c]),
            false,
        ));
    }
    channels.push(channel("depth.Z", frame.depth.iter().copied(), true));

    // One custom attribute only: the crate keeps them in a hash map, whose
    // order (and so the header's bytes) would vary from run to run with two.
    let mut attributes = LayerAttributes {
        software_name: Some(Text::from("stoneweather")),
        comments: Some(Text::from(
            format!("seed {}, {} samples per pixel", frame.seed, frame.spp).as_str(),
        )),
        ..Default::default()
    };
    attributes.other.insert(
        Text::from("stoneweather:spp"),
        AttributeValue::I32(i32::try_from(frame.spp).unwrap_or(i32::MAX)),
    );
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new((w, h), attributes, encoding, AnyChannels::sort(channels));
    let mut bytes = std::io::Cursor::new(Vec::new());
    // Compressed on this thread, so that nothing in the bytes can depend on
    // the scheduling of threads (frames are small next to their rendering).
    Image::from_layer(layer)
        .write()
        .non_parallel()
        .to_buffered(&mut bytes)
        .map_err(|e| e.to_string())?;
    Ok(bytes.into_inner())
}

fn channel(name: &str, values: impl Iterator<Item = f32>, float: bool) -> AnyChannel<FlatSamples> {
    let samples = if float {
        FlatSamples::F32(values.collect())
    } else {
        FlatSamples::F16(values.map(f16::from_f32).collect())
    };
    AnyChannel::new(name, samples)
}

/// Writes `frame` to `path` (atomically: no partial file on failure).
pub fn write(path: &Path, frame: &Frame) -> std::result::Result<(), ExrError> {
    let bytes = encode(frame).map_err(|message| ExrError::Encode {
        path: path.to_path_buf(),
        message,
    })?;
    super::write_atomic(path, &bytes).map_err(|source| ExrError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads the first RGB(A) layer of the EXR at `path` as a lat-long
/// environment. The header's size is checked before any pixel is allocated,
/// and every texel must be a finite radiance ≥ 0.
pub fn read_lat_long(path: &Path) -> std::result::Result<LatLong, ExrError> {
    let bytes = super::read_bytes(path).map_err(|e| ExrError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let unreadable = |e: exr::error::Error| ExrError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let meta = MetaData::read_from_buffered(bytes.as_slice(), false).map_err(unreadable)?;
    for header in meta.headers.iter() {
        let size = header.layer_size;
        if size.0 == 0 || size.1 == 0 || size.0 > MAX_ENV_SIDE || size.1 > MAX_ENV_SIDE {
            return Err(ExrError::Size {
                path: path.to_path_buf(),
                width: size.0,
                height: size.1,
            });
        }
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| LatLong {
                width: size.0,
                height: size.1,
                texels: vec![[0.0; 3]; size.0 * size.1],
            },
            |env: &mut LatLong, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                let i = pos.1 * env.width + pos.0;
                env.texels[i] = [r, g, b];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes.as_slice()))
        .map_err(unreadable)?;
    let env = image.layer_data.channel_data.pixels;
    for (i, t) in env.texels.iter().enumerate() {
        if let Some(&value) = t.iter().find(|v| !v.is_finite() || **v < 0.0) {
            return Err(ExrError::Texel {
                path: path.to_path_buf(),
                x: i % env.width,
                y: i / env.width,
                value,
            });
        }
    }
    Ok(env)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::film::{Pixel, Surface};
    use crate::render::integrator::PathRadiance;

    fn frame() -> Frame {
        let pixels = (0..6)
            .map(|i| {
                let mut p = Pixel::default();
                let r = PathRadiance {
                    direct: i as f64 * 0.25,
                    indirect: 0.5,
                };
                p.add(
                    &[r; 3],
                    Some(Surface {
                        albedo: [0.7, 0.6, 0.5],
                        normal: glam::DVec3::Z,
                        depth: 3.25,
                    }),
                );
                p
            })
            .collect();
        Frame::from_pixels(3, 2, 1, 7, pixels)
    }

    /// Our own reader (the `exr` crate's) finds every channel with its
    /// values; the independent check through OpenImageIO is in tests/.
    #[test]
    fn frame_round_trips_with_every_channel() {
        let f = frame();
        let bytes = encode(&f).unwrap();
        let image = read_all_flat_layers_from_file_bytes(&bytes);
        let layer = &image.layer_data[0];
        let names: Vec<String> = layer
            .channel_data
            .list
            .iter()
            .map(|c| c.name.to_string())
            .collect();
        for n in [
            "A",
            "B",
            "G",
            "R",
            "albedo.B",
            "depth.Z",
            "direct.R",
            "indirect.G",
            "normal.Z",
            "variance.R",
        ] {
            assert!(names.iter().any(|m| m == n), "{n} missing from {names:?}");
        }
        let get = |name: &str| {
            let c = layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == name)
                .unwrap();
            (0..6)
                .map(|i| c.sample_data.value_by_flat_index(i).to_f32())
                .collect::<Vec<_>>()
        };
        assert_eq!(get("R")[5], 5.0 * 0.25 + 0.5);
        assert_eq!(get("depth.Z")[0], 3.25);
        assert_eq!(get("normal.Z")[2], 1.0);
        assert_eq!(get("A")[1], 1.0);
    }

    fn read_all_flat_layers_from_file_bytes(bytes: &[u8]) -> FlatImage {
        read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(bytes))
            .unwrap()
    }

    /// Radiance beyond half's range keeps its value in float channels.
    #[test]
    fn radiance_beyond_half_becomes_float() {
        let mut f = frame();
        f.beauty[0][0] = 1.0e6;
        let image = read_all_flat_layers_from_file_bytes(&encode(&f).unwrap());
        let r = image.layer_data[0]
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == "R")
            .unwrap();
        assert_eq!(r.sample_data.value_by_flat_index(0).to_f32(), 1.0e6);
    }

    #[test]
    fn lat_long_round_trips_and_refuses_bad_texels() {
        let dir = std::env::temp_dir().join(format!("sw-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("env.exr");
        write(&path, &frame()).unwrap();
        let env = read_lat_long(&path).unwrap();
        assert_eq!((env.width, env.height), (3, 2));
        assert_eq!(env.texels[5][1], 5.0 * 0.25 + 0.5);
        let mut bad = frame();
        bad.beauty[4][2] = -1.0;
        write(&path, &bad).unwrap();
        let e = read_lat_long(&path).unwrap_err().to_string();
        assert!(e.contains("texel (1, 1)"), "{e}");
        std::fs::write(&path, b"not an exr").unwrap();
        assert!(matches!(read_lat_long(&path), Err(ExrError::Read { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
