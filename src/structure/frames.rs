//! [`Frame`]: one model of the file after filtering.

use glam::Vec3;

use super::Element;

/// One model of the file after filtering.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    pub positions: Vec<Vec3>,
    pub elements: Vec<Element>,
}

impl Frame {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}
