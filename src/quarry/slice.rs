//! A slice of a stone's color through its unit cube, as 8-bit sRGB pixels.
//!
//! The unit cube is [0, 1]³ meters of the stone's own frame. Pixel (i, j) of an
//! n × n slice at `axis = value` samples the centre of its square: the two other
//! axes run from 0 to 1 left to right and bottom to top (x then y for a z slice,
//! x then z for a y slice, y then z for an x slice).

use super::{optics, Stone};
use glam::DVec3;
use rayon::prelude::*;

/// The axis a slice is normal to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

/// The point of pixel (column `i`, row `j` from the top) of an `n × n` slice.
pub fn pixel_point(axis: Axis, value: f64, n: usize, i: usize, j: usize) -> DVec3 {
    let a = (i as f64 + 0.5) / n as f64;
    let b = 1.0 - (j as f64 + 0.5) / n as f64;
    match axis {
        Axis::X => DVec3::new(value, a, b),
        Axis::Y => DVec3::new(a, value, b),
        Axis::Z => DVec3::new(a, b, value),
    }
}

/// The slice as rows of RGB bytes, top row first (`3 n²` bytes).
pub fn color_slice(stone: &Stone, axis: Axis, value: f64, n: usize) -> Vec<u8> {
    let mut rgb = vec![0u8; 3 * n * n];
    rgb.par_chunks_mut(3 * n).enumerate().for_each(|(j, row)| {
        for i in 0..n {
            let c = stone.sample(pixel_point(axis, value, n, i, j)).color;
            for k in 0..3 {
                row[3 * i + k] = optics::linear_to_srgb8(c[k]);
            }
        }
    });
    rgb
}
