//! Camera placement: a frame of atoms and a viewport become camera-space
//! atoms with radii, ready to draw. The sketch rasterizer and the teacher
//! renderer (through the scene JSON) both consume exactly this.

use glam::{DVec3, Vec3};
use serde::Serialize;

use crate::geometry::{self, CLOSEST_Z, ElementClass, Projection};
use crate::structure::{Element, Frame};
use crate::viewport::{Viewport, ViewportSpec};

#[derive(Clone, Copy, Debug)]
pub struct SceneAtom {
    /// Camera-space centre in Å (+z away from the camera, +y image-down).
    pub pos: Vec3,
    /// Van der Waals radius in Å.
    pub radius: f32,
    pub element: Element,
    pub class: ElementClass,
    /// Index of the atom in its frame (selections refer to frame atoms).
    pub index: u32,
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub projection: Projection,
    /// Atoms that are drawn (on canvas), in input order.
    pub atoms: Vec<SceneAtom>,
    /// Largest shading depth among drawn atoms (Å).
    pub d_max: f32,
    pub atoms_total: usize,
    pub atoms_off_canvas: usize,
    /// The viewport actually used (`fit` resolved to a distance).
    pub viewport: Viewport,
}

/// Class and radius per element, memoised: a structure has a handful of
/// distinct elements, and the string tables are too slow to consult once
/// per atom of a million-atom scene.
#[derive(Default)]
struct ElementLookup(Vec<(Element, ElementClass, f32)>);

impl ElementLookup {
    #[inline]
    fn get(&mut self, e: Element) -> (ElementClass, f32) {
        if let Some(&(_, c, r)) = self.0.iter().find(|(k, _, _)| *k == e) {
            return (c, r);
        }
        let entry = (
            ElementClass::of(e.as_str()),
            geometry::vdw_radius(e.as_str()),
        );
        self.0.push((e, entry.0, entry.1));
        entry
    }
}

/// Mean of the positions, accumulated in f64 so a million atoms far from
/// the origin centre exactly.
pub fn centroid(positions: &[Vec3]) -> Vec3 {
    let sum: DVec3 = positions.iter().map(|p| p.as_dvec3()).sum();
    (sum / positions.len().max(1) as f64).as_vec3()
}

impl Scene {
    /// Centres the frame on its mean, applies the viewport, pushes the
    /// molecule back to the closest allowed distance and keeps the atoms
    /// whose discs touch the `size`×`size` canvas.
    pub fn build(frame: &Frame, viewport: &Viewport, size: u32) -> Scene {
        let projection = Projection::new(size);
        let centre = centroid(&frame.positions);
        let mut lookup = ElementLookup::default();
        let mut atoms: Vec<SceneAtom> = frame
            .positions
            .iter()
            .zip(&frame.elements)
            .enumerate()
            .map(|(i, (p, e))| {
                let (class, radius) = lookup.get(*e);
                SceneAtom {
                    pos: viewport.rotation * (*p - centre),
                    radius,
                    element: *e,
                    class,
                    index: i as u32,
                }
            })
            .collect();
        let viewport = viewport.fitted(atoms.iter().map(|a| (a.pos, a.radius)));
        let mut offset = viewport.offset();
        let min_z = atoms.iter().map(|a| a.pos.z).fold(f32::INFINITY, f32::min) + offset.z;
        if min_z < CLOSEST_Z {
            offset.z += CLOSEST_Z - min_z;
        }
        let mut d_max = 0.0f32;
        atoms.retain_mut(|a| {
            a.pos += offset;
            let (u, v) = projection.project(a.pos);
            if !projection.on_canvas(u, v, projection.radius_px(a.radius, a.pos.z)) {
                return false;
            }
            d_max = d_max.max(geometry::depth(a.pos));
            true
        });
        Scene {
            projection,
            atoms_total: frame.len(),
            atoms_off_canvas: frame.len() - atoms.len(),
            atoms,
            d_max,
            viewport,
        }
    }

    /// The scene JSON that the teacher renderer consumes (format documented
    /// in README "Scene JSON"); columnar to stay compact.
    pub fn to_json<'a>(&'a self, sketch_version: &'a str) -> SceneJson<'a> {
        let c = self.projection.principal_point();
        SceneJson {
            format: "prot2prot-scene",
            version: 1,
            sketch_version,
            image_size: self.projection.size,
            focal_px: self.projection.focal_px,
            principal_point: [c, c],
            d_max: self.d_max,
            atoms_total: self.atoms_total,
            atoms_drawn: self.atoms.len(),
            atoms_off_canvas: self.atoms_off_canvas,
            viewport: self.viewport.to_spec(),
            atoms: Columns {
                x: self.atoms.iter().map(|a| a.pos.x).collect(),
                y: self.atoms.iter().map(|a| a.pos.y).collect(),
                z: self.atoms.iter().map(|a| a.pos.z).collect(),
                radius: self.atoms.iter().map(|a| a.radius).collect(),
                element: self.atoms.iter().map(|a| a.element.as_str()).collect(),
            },
        }
    }
}

/// Serialized form of a [`Scene`] (f32 values keep their shortest form).
#[derive(Serialize)]
pub struct SceneJson<'a> {
    pub format: &'static str,
    pub version: u32,
    pub sketch_version: &'a str,
    pub image_size: u32,
    pub focal_px: f32,
    pub principal_point: [f32; 2],
    pub d_max: f32,
    pub atoms_total: usize,
    pub atoms_drawn: usize,
    pub atoms_off_canvas: usize,
    pub viewport: ViewportSpec,
    pub atoms: Columns<'a>,
}

#[derive(Serialize)]
pub struct Columns<'a> {
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub z: Vec<f32>,
    pub radius: Vec<f32>,
    pub element: Vec<&'a str>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(points: &[[f32; 3]]) -> Frame {
        let mut f = Frame::default();
        for p in points {
            f.push(Vec3::from_array(*p), Element::new("C").unwrap(), "A", 1);
        }
        f
    }

    #[test]
    fn centres_rotates_offsets_and_pushes_back() {
        let f = frame(&[[10.0, 0.0, 0.0], [12.0, 0.0, 0.0]]);
        let s = Scene::build(&f, &Viewport::default(), 256);
        assert_eq!(s.atoms.len(), 2);
        assert!((s.atoms[0].pos - Vec3::new(-1.0, 0.0, 150.0)).length() < 1e-5);
        // Too close: pushed back so the nearest atom sits at z = 15.
        let near = Viewport {
            dist: 2.0,
            ..Viewport::default()
        };
        let f = frame(&[[0.0, 0.0, -10.0], [0.0, 0.0, 10.0]]);
        let s = Scene::build(&f, &near, 256);
        assert!((s.atoms[0].pos.z - 15.0).abs() < 1e-5);
        assert!((s.atoms[1].pos.z - 35.0).abs() < 1e-5);
        assert!((s.d_max - 35.0).abs() < 1e-5);
    }

    #[test]
    fn pan_moves_up_as_negative_image_y_and_off_canvas_atoms_are_counted() {
        let f = frame(&[[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [-1000.0, 0.0, 0.0]]);
        let v = Viewport {
            pan: glam::Vec2::new(0.0, 5.0),
            ..Viewport::default()
        };
        let s = Scene::build(&f, &v, 512);
        assert_eq!(s.atoms.len(), 1);
        assert_eq!(s.atoms_off_canvas, 2);
        assert!((s.atoms[0].pos.y + 5.0).abs() < 1e-5);
    }
}
