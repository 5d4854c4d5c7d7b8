//! The value types a grid can hold: `f32` (OpenVDB `float`) and `[f32; 3]`
//! (OpenVDB `vec3s`), with their little-endian and half-float encodings.

use half::f16;

/// A voxel value type. Encodings follow OpenVDB: little-endian IEEE floats,
/// and for half precision IEEE binary16 per component, rounded to nearest even
/// (as Imath's `half(float)` does).
pub trait VoxelValue: Copy + PartialEq + Default + Send + Sync + std::fmt::Debug + 'static {
    /// OpenVDB's value type name: `float` or `vec3s` (used in `Tree_float_5_4_3`).
    const TYPE_NAME: &'static str;
    /// Bytes per value at full precision.
    const SIZE: usize;
    /// Bytes per value at half precision.
    const HALF_SIZE: usize;
    /// Appends the full-precision little-endian bytes.
    fn put(&self, out: &mut Vec<u8>);
    /// Appends the half-precision little-endian bytes.
    fn put_half(&self, out: &mut Vec<u8>);
    /// Decodes `SIZE` bytes.
    fn get(b: &[u8]) -> Self;
    /// Decodes `HALF_SIZE` bytes.
    fn get_half(b: &[u8]) -> Self;
    /// The value after a round trip through half precision.
    fn to_half_precision(self) -> Self;
    /// `-self` (OpenVDB's `math::negative`).
    fn negative(self) -> Self;
    /// `a + (b - a) * t`, per component.
    fn lerp(a: Self, b: Self, t: f32) -> Self;
    /// The components, for statistics.
    fn components(&self) -> &[f32];
}

impl VoxelValue for f32 {
    const TYPE_NAME: &'static str = "float";
    const SIZE: usize = 4;
    const HALF_SIZE: usize = 2;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn put_half(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&f16::from_f32(*self).to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
    fn get_half(b: &[u8]) -> Self {
        f16::from_le_bytes([b[0], b[1]]).to_f32()
    }
    fn to_half_precision(self) -> Self {
        f16::from_f32(self).to_f32()
    }
    fn negative(self) -> Self {
        -self
    }
    fn lerp(a: Self, b: Self, t: f32) -> Self {
        a + (b - a) * t
    }
    fn components(&self) -> &[f32] {
        std::slice::from_ref(self)
    }
}

impl VoxelValue for [f32; 3] {
    const TYPE_NAME: &'static str = "vec3s";
    const SIZE: usize = 12;
    const HALF_SIZE: usize = 6;
    fn put(&self, out: &mut Vec<u8>) {
        for c in self {
            c.put(out);
        }
    }
    fn put_half(&self, out: &mut Vec<u8>) {
        for c in self {
            c.put_half(out);
        }
    }
    fn get(b: &[u8]) -> Self {
        [f32::get(&b[0..4]), f32::get(&b[4..8]), f32::get(&b[8..12])]
    }
    fn get_half(b: &[u8]) -> Self {
        [
            f32::get_half(&b[0..2]),
            f32::get_half(&b[2..4]),
            f32::get_half(&b[4..6]),
        ]
    }
    fn to_half_precision(self) -> Self {
        self.map(f32::to_half_precision)
    }
    fn negative(self) -> Self {
        self.map(|c| -c)
    }
    fn lerp(a: Self, b: Self, t: f32) -> Self {
        [
            f32::lerp(a[0], b[0], t),
            f32::lerp(a[1], b[1], t),
            f32::lerp(a[2], b[2], t),
        ]
    }
    fn components(&self) -> &[f32] {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_conversion_rounds_to_nearest_even() {
        // 1 + 2^-11 lies halfway between 1 and 1 + 2^-10: ties go to even (1.0).
        assert_eq!((1.0f32 + 2f32.powi(-11)).to_half_precision(), 1.0);
        // 1 + 3 * 2^-11 lies halfway between 1+2^-10 and 1+2^-9: goes to 1+2^-9.
        assert_eq!(
            (1.0f32 + 3.0 * 2f32.powi(-11)).to_half_precision(),
            1.0 + 2f32.powi(-9)
        );
        assert_eq!(0.3f32.to_half_precision(), 0.300_048_83);
        assert_eq!(70000.0f32.to_half_precision(), f32::INFINITY);
        let mut b = Vec::new();
        0.5f32.put_half(&mut b);
        assert_eq!(b, vec![0x00, 0x38]);
        assert_eq!(f32::get_half(&b), 0.5);
    }

    #[test]
    fn vec3_encodings_round_trip() {
        let v = [1.5f32, -2.25, 1e-3];
        let mut b = Vec::new();
        v.put(&mut b);
        assert_eq!(b.len(), 12);
        assert_eq!(<[f32; 3]>::get(&b), v);
        let mut h = Vec::new();
        v.put_half(&mut h);
        assert_eq!(h.len(), 6);
        assert_eq!(<[f32; 3]>::get_half(&h), v.to_half_precision());
    }
}
