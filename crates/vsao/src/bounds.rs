//! The value types that bound the scene and the voxel grid: the scene's world-space box
//! ([`Bounds`]) and the view-depth interval the depth bins divide ([`BinRange`]). A leaf: the
//! camera, the scene, the frame constants and the voxelization all use them, and it uses none of
//! them.

use glam::Vec3;

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    /// The empty box, which any point grows.
    pub const EMPTY: Bounds = Bounds { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }
    /// The eight corners, for projecting the box into a camera.
    pub fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            Vec3::new(a.x, a.y, a.z),
            Vec3::new(b.x, a.y, a.z),
            Vec3::new(a.x, b.y, a.z),
            Vec3::new(b.x, b.y, a.z),
            Vec3::new(a.x, a.y, b.z),
            Vec3::new(b.x, a.y, b.z),
            Vec3::new(a.x, b.y, b.z),
            Vec3::new(b.x, b.y, b.z),
        ]
    }
}

/// The view-depth interval the bins divide, world units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BinRange {
    pub near: f32,
    pub far: f32,
}
