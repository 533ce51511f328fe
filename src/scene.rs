//! Camera placement: a frame of atoms and a viewport become camera-space
//! atoms with radii, ready to draw. The sketch rasterizer and the teacher
//! renderer (through the scene JSON) both consume exactly this.

use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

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

/// The atoms whose discs touch the canvas, and the largest shading depth
/// among them.
fn on_canvas(
    projection: &Projection,
    atoms: impl Iterator<Item = SceneAtom>,
) -> (Vec<SceneAtom>, f32) {
    let mut d_max = 0.0f32;
    let kept = atoms
        .filter(|a| {
            let (u, v) = projection.project(a.pos);
            let keep = projection.on_canvas(u, v, projection.radius_px(a.radius, a.pos.z));
            if keep {
                d_max = d_max.max(geometry::depth(a.pos));
            }
            keep
        })
        .collect();
    (kept, d_max)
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
        for a in &mut atoms {
            a.pos += offset;
        }
        let (atoms, d_max) = on_canvas(&projection, atoms.into_iter());
        Scene {
            projection,
            atoms_total: frame.len(),
            atoms_off_canvas: frame.len() - atoms.len(),
            atoms,
            d_max,
            viewport,
        }
    }

    /// The same camera-space atoms framed at another image size (the focal
    /// length scales with it, so the picture is the same, in more or fewer
    /// pixels).
    pub fn at_size(&self, size: u32) -> Scene {
        let projection = Projection::new(size);
        let (atoms, d_max) = on_canvas(&projection, self.atoms.iter().copied());
        Scene {
            projection,
            atoms_off_canvas: self.atoms_total - atoms.len(),
            atoms_total: self.atoms_total,
            atoms,
            d_max,
            viewport: self.viewport,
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

/// The parts of a scene JSON that [`Scene::from_json`] reads back.
#[derive(Deserialize)]
struct SceneFile {
    format: String,
    version: u32,
    sketch_version: String,
    atoms_total: usize,
    viewport: serde_json::Value,
    atoms: ColumnsIn,
}

#[derive(Deserialize)]
struct ColumnsIn {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    radius: Vec<f32>,
    element: Vec<String>,
}

impl Scene {
    /// A scene JSON (from [`Scene::to_json`]) drawn again at `size`: the
    /// same camera-space atoms and radii (f32 values round-trip exactly), so
    /// at the original size the sketch is bit-identical, and at another size
    /// it is the one the structure would give there. Returns the scene and
    /// the sketch version it was made for.
    pub fn from_json(text: &str, size: u32) -> Result<(Scene, String), String> {
        let f: SceneFile = serde_json::from_str(text).map_err(|e| format!("scene JSON: {e}"))?;
        if f.format != "prot2prot-scene" || f.version != 1 {
            return Err(format!(
                "scene JSON: expected format \"prot2prot-scene\" version 1, found {:?} version {}",
                f.format, f.version
            ));
        }
        let c = &f.atoms;
        let n = c.x.len();
        if [c.y.len(), c.z.len(), c.radius.len(), c.element.len()] != [n; 4] {
            return Err("scene JSON: atoms.x, y, z, radius and element differ in length".into());
        }
        let viewport =
            Viewport::parse(&f.viewport.to_string()).map_err(|e| format!("scene JSON: {e}"))?;
        let projection = Projection::new(size);
        let mut atoms = Vec::with_capacity(n);
        for i in 0..n {
            let element = Element::new(&c.element[i]).ok_or_else(|| {
                format!(
                    "scene JSON: atoms.element[{i}]: unknown element {:?}",
                    c.element[i]
                )
            })?;
            let (pos, radius) = (Vec3::new(c.x[i], c.y[i], c.z[i]), c.radius[i]);
            if !(pos.is_finite() && radius.is_finite() && radius > 0.0 && pos.z > 0.0) {
                return Err(format!(
                    "scene JSON: atom {i}: position must be finite and in front of the camera (z > 0), radius > 0"
                ));
            }
            atoms.push(SceneAtom {
                pos,
                radius,
                element,
                class: ElementClass::of(element.as_str()),
                index: i as u32,
            });
        }
        let (atoms, d_max) = on_canvas(&projection, atoms.into_iter());
        let atoms_total = f.atoms_total.max(n);
        let scene = Scene {
            projection,
            atoms_total,
            atoms_off_canvas: atoms_total - atoms.len(),
            atoms,
            d_max,
            viewport,
        };
        Ok((scene, f.sketch_version))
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
    fn scene_json_reads_back_exactly_and_at_other_sizes() {
        // Twenty atoms near the origin and one far out (off canvas).
        let mut points: Vec<[f32; 3]> = (0..20)
            .map(|i| [0.37 * i as f32, (i % 3) as f32 - 1.1, 0.2 * (i % 5) as f32])
            .collect();
        points.push([600.0, 0.0, 0.0]);
        let f = frame(&points);
        let s = Scene::build(&f, &Viewport::default(), 256);
        let text = serde_json::to_string(&s.to_json("p2p-precise-1")).unwrap();
        let (back, version) = Scene::from_json(&text, 256).unwrap();
        assert_eq!(version, "p2p-precise-1");
        assert_eq!((s.atoms.len(), s.atoms_off_canvas), (20, 1));
        assert_eq!((back.atoms.len(), back.atoms_off_canvas), (20, 1));
        for (a, b) in s.atoms.iter().zip(&back.atoms) {
            assert_eq!((a.pos, a.radius, a.element), (b.pos, b.radius, b.element));
        }
        assert_eq!(back.d_max, s.d_max);
        // At 1024 the focal length scales: the same atoms, four times the pixels.
        let (big, _) = Scene::from_json(&text, 1024).unwrap();
        assert_eq!(big.projection.focal_px, s.projection.focal_px * 4.0);
        assert_eq!(big.atoms.len(), 20);
        let bad = text.replace("\"radius\":[", "\"radius\":[1.0,");
        assert!(
            Scene::from_json(&bad, 256)
                .unwrap_err()
                .contains("differ in length")
        );
        assert!(
            Scene::from_json("{}", 256)
                .unwrap_err()
                .starts_with("scene JSON")
        );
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
