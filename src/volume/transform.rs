//! World ↔ index mapping: a uniform voxel size plus a translation, the linear
//! transforms OpenVDB calls `UniformScaleMap` and `UniformScaleTranslateMap`.
//!
//! Voxel centres sit at integer index coordinates (OpenVDB's cell-centred
//! convention): world = index × voxel_size + translation.

use serde::Serialize;

/// A uniform-scale, translate transform. Units are world units (metres in
/// this pipeline).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Transform {
    /// Edge length of a voxel; must be finite and positive.
    pub(crate) voxel_size: f64,
    /// World position of index (0, 0, 0).
    pub(crate) translation: [f64; 3],
}

impl Default for Transform {
    /// Voxel size 1, no translation (OpenVDB's default transform).
    fn default() -> Self {
        Transform::new(1.0, [0.0; 3])
    }
}

impl Transform {
    pub fn new(voxel_size: f64, translation: [f64; 3]) -> Self {
        Transform {
            voxel_size,
            translation,
        }
    }

    /// World position of an index-space point.
    pub fn index_to_world(&self, ijk: [f64; 3]) -> [f64; 3] {
        [
            ijk[0] * self.voxel_size + self.translation[0],
            ijk[1] * self.voxel_size + self.translation[1],
            ijk[2] * self.voxel_size + self.translation[2],
        ]
    }

    /// Continuous index-space position of a world point.
    pub fn world_to_index(&self, p: [f64; 3]) -> [f64; 3] {
        [
            (p[0] - self.translation[0]) / self.voxel_size,
            (p[1] - self.translation[1]) / self.voxel_size,
            (p[2] - self.translation[2]) / self.voxel_size,
        ]
    }

    /// Is this a valid transform (finite, positive voxel size, finite translation)?
    pub fn is_valid(&self) -> bool {
        self.voxel_size.is_finite()
            && self.voxel_size > 0.0
            && self.translation.iter().all(|t| t.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_world_round_trip() {
        let t = Transform::new(0.25, [1.0, -2.0, 0.5]);
        assert_eq!(t.index_to_world([4.0, 0.0, -2.0]), [2.0, -2.0, 0.0]);
        assert_eq!(t.world_to_index([2.0, -2.0, 0.0]), [4.0, 0.0, -2.0]);
        assert!(t.is_valid());
        assert!(!Transform::new(0.0, [0.0; 3]).is_valid());
    }
}
