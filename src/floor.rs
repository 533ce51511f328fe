//! chalk_shadow's floor: the ground shadow of the teacher's shadow-catching
//! floor, computed from the scene and added to the chalk generator's render.
//!
//! The teacher renders chalk_shadow as chalk plus a white floor below the
//! molecule that only receives shadows (training/teacher/render.py
//! `_setup_floor`): the molecule's pixels are chalk's, and the floor is a
//! function of the geometry and the studio rig alone. A generator trained to
//! paint it never learnt where the shadow falls (training/pix2pix/README.md,
//! "chalk_shadow's floor"); computed, it falls where the teacher's does.
//!
//! The floor's radiance is emission + albedo·sky + Σᵢ albedo/π·Eᵢ·cos θᵢ·Vᵢ,
//! with Vᵢ the visible fraction of sun i's disc, sampled by directions
//! across it, each an orthographic shadow map of the atoms; the sky's share
//! likewise, by directions over the hemisphere. The light that the molecule
//! reflects onto the floor is one fitted constant ([`SKY_HIDDEN_LOST`]).

use std::sync::LazyLock;

use glam::Vec3;
use image::{GrayImage, RgbImage};
use rayon::prelude::*;
use serde::Deserialize;

use crate::scene::{Scene, SceneAtom};

/// The chalk styles' studio rig, shared with the teacher (styles.py reads
/// the same file).
const STUDIO_JSON: &str = include_str!("studio.json");

#[derive(Debug, Deserialize)]
struct Light {
    /// Direction the light comes from, Blender world axes (x right, y up,
    /// z towards the camera).
    from: [f32; 3],
    /// Angular diameter of the sun's disc.
    angle_deg: f32,
    /// Irradiance (W/m²) on a surface facing the sun.
    strength: f32,
}

#[derive(Debug, Deserialize)]
struct Rig {
    lights: Vec<Light>,
    /// Radiance of chalk's uniform white sky.
    chalk_world_strength: f32,
    /// Distance from the lowest atom to the floor, in units of the scene's
    /// bounding radius.
    floor_gap: f32,
    floor_albedo: f32,
    /// Camera-only white added to the floor, which over-exposes the lit
    /// floor to pure white.
    floor_emission: f32,
    /// Linear radiance mapped to 255.
    white_level: f32,
}

static RIG: LazyLock<Rig> = LazyLock::new(|| {
    serde_json::from_str(STUDIO_JSON).expect("src/studio.json is a valid rig (unit-tested)")
});

/// Directions sampled across each sun's disc (a Vogel spiral) and over the
/// sky's hemisphere.
/// Each carries at most this much of the floor's radiance (1 = white: about
/// 1.3 grey levels in a shadow) so that penumbras are smooth, and no
/// source gets fewer than `MIN_SAMPLES`: the key light gets 58.
const MAX_SAMPLE_SHARE: f32 = 0.01;
const MIN_SAMPLES: usize = 8;
/// The share of the hidden sky's light that the floor loses: the molecule
/// hiding it reflects the rest onto the floor (fitted on 30 train views'
/// chalk_shadow backgrounds: mean error 0.60 levels with none lost, 0.30
/// with 0.7, 0.31 with all).
const SKY_HIDDEN_LOST: f32 = 0.7;
/// Shadow-map cells across the scene, at most; cells are never finer than
/// [`MIN_CELL`] Å, finer than any penumbra (the floor lies at least
/// `floor_gap` of the scene's radius below the atoms). Half of it scored
/// the same against the teacher (SSIM 0.9968 on the 200 test views) at 1.6×
/// the time.
const MAP_CELLS: f32 = 1024.0;
/// The finest grid the floor is computed on (pixels across); larger images
/// resample it. Measured at 1024² against the full grid: see README.md
/// "chalk_shadow's floor".
const MAX_GRID: usize = 512;
const MIN_CELL: f32 = 1.0;

/// One sun direction of the shadow sampling and the radiance it carries.
struct Ray {
    /// Camera space, towards the light.
    dir: Vec3,
    /// The floor radiance lost where this direction is blocked.
    weight: f32,
}

/// The floor at every pixel of a scene's image, as linear radiance over the
/// white level (the background's white is 1; the lit floor, over-exposed,
/// is above it).
pub struct Floor {
    size: u32,
    radiance: Vec<f32>,
}

impl Floor {
    /// The floor as the teacher's levels step shows it (8-bit sRGB).
    pub fn to_gray(&self) -> GrayImage {
        let px = self.radiance.iter().map(|&l| srgb_byte(l)).collect();
        GrayImage::from_raw(self.size, self.size, px).expect("size² pixels")
    }
}

/// The floor of `scene`, or `None` where none is drawn: an empty scene, or
/// the camera at or below the floor (which would hide the molecule; the
/// teacher leaves the floor out then too). Above the horizon the
/// background stays white.
pub fn floor(scene: &Scene) -> Option<Floor> {
    let atoms = &scene.atoms;
    let (lo, hi) = atoms.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), a| (lo.min(a.pos - a.radius), hi.max(a.pos + a.radius)),
    );
    if atoms.is_empty() {
        return None;
    }
    let rig = &*RIG;
    // As the teacher's `_bounds`; camera space has y down, so the floor
    // lies below the largest y.
    let extent = ((hi - lo).length() / 2.0).max(2.0);
    let floor_y = hi.y + rig.floor_gap * extent;
    if floor_y <= 0.0 {
        return None;
    }
    // Shadows are soft: above MAX_GRID pixels the floor is computed on a
    // coarser grid of the same camera and resampled (bilinear).
    let size = scene.projection.size as usize;
    let step = size.div_ceil(MAX_GRID);
    let n = size.div_ceil(step);
    let grid = radiance(
        atoms,
        floor_y,
        n,
        scene.projection.focal_px / step as f32,
        scene.projection.principal_point() / step as f32,
    );
    let radiance = if step == 1 {
        grid
    } else {
        resample(&grid, n, size, step)
    };
    Some(Floor {
        size: size as u32,
        radiance,
    })
}

/// The floor's radiance over the white level on an n² pixel grid of a
/// camera with focal length `focal` and principal point (c, c), pixels.
fn radiance(atoms: &[SceneAtom], floor_y: f32, size: usize, focal: f32, c: f32) -> Vec<f32> {
    let rig = &*RIG;
    // The floor fills the rows whose rays go down (below the horizon, the
    // image centre); its pixels are contiguous from the first such row.
    // Along row j the floor point moves linearly, by `depth[j] / focal` in
    // x per pixel, from `row_start(j)`.
    let first_row = (0..size).find(|&j| j as f32 + 0.5 > c).unwrap_or(size);
    let depth: Vec<f32> = (first_row..size)
        .map(|j| floor_y / ((j as f32 + 0.5 - c) / focal))
        .collect();
    let row_start = |r: usize| Vec3::new((0.5 - c) / focal * depth[r], floor_y, depth[r]);

    let albedo = rig.floor_albedo;
    let sky = albedo * rig.chalk_world_strength;
    let mut lit = rig.floor_emission + sky;
    // The sky the molecule hides: cosine-weighted directions over the
    // floor's hemisphere (world +y up).
    let sky_lost = sky * SKY_HIDDEN_LOST;
    let n = samples(sky_lost);
    let mut rays: Vec<Ray> = vogel_disc(n)
        .map(|(x, z)| {
            let up = (1.0 - x * x - z * z).max(0.0).sqrt();
            Ray {
                dir: Vec3::new(x, -up, -z),
                weight: sky_lost / n as f32,
            }
        })
        .collect();
    for light in &rig.lights {
        let from = Vec3::from(light.from).normalize();
        // The floor faces world +y.
        let irradiance = albedo / std::f32::consts::PI * light.strength * from.y.max(0.0);
        if irradiance <= 0.0 {
            continue;
        }
        lit += irradiance;
        let towards = Vec3::new(from.x, -from.y, -from.z); // world → camera axes
        let half = (light.angle_deg.to_radians() / 2.0).tan();
        let n = samples(irradiance);
        rays.extend(sun_disc(towards, half, n).map(|dir| Ray {
            dir,
            weight: irradiance / n as f32,
        }));
    }
    // One accumulator per worker (a per-split one would cost an image of
    // floats each), summed at the end.
    let n_floor = depth.len() * size;
    let per_worker = rays.len().div_ceil(rayon::current_num_threads().max(1));
    let lost = rays
        .par_chunks(per_worker.max(1))
        .map(|chunk| {
            let mut lost = vec![0.0f32; n_floor];
            let mut map = ShadowMap::default();
            for ray in chunk {
                map.draw(atoms, ray.dir);
                for (r, row) in lost.chunks_exact_mut(size).enumerate() {
                    let step = Vec3::new(depth[r] / focal, 0.0, 0.0);
                    for i in map.crossing(row_start(r), step, size) {
                        if map.blocks(row_start(r) + step * i as f32) {
                            row[i] += ray.weight;
                        }
                    }
                }
            }
            lost
        })
        .reduce(
            || vec![0.0f32; n_floor],
            |mut a, b| {
                a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                a
            },
        );

    let mut radiance = vec![1.0f32; size * size];
    for (r, l) in radiance[first_row * size..].iter_mut().zip(&lost) {
        *r = (lit - l) / rig.white_level;
    }
    radiance
}

/// A `size`² image from an n² grid whose pixel k spans image pixels
/// [k·step, (k + 1)·step), bilinear between grid pixel centres.
fn resample(grid: &[f32], n: usize, size: usize, step: usize) -> Vec<f32> {
    // Where image pixel i's centre falls on the grid: lower index and weight.
    let at: Vec<(usize, usize, f32)> = (0..size)
        .map(|i| {
            let u = ((i as f32 + 0.5) / step as f32 - 0.5).clamp(0.0, (n - 1) as f32);
            let k = (u as usize).min(n.saturating_sub(2));
            (k, (k + 1).min(n - 1), u - k as f32)
        })
        .collect();
    let mut out = Vec::with_capacity(size * size);
    for &(j0, j1, wy) in &at {
        let (r0, r1) = (&grid[j0 * n..][..n], &grid[j1 * n..][..n]);
        out.extend(at.iter().map(|&(i0, i1, wx)| {
            let top = r0[i0] + (r0[i1] - r0[i0]) * wx;
            let bottom = r1[i0] + (r1[i1] - r1[i0]) * wx;
            top + (bottom - top) * wy
        }));
    }
    out
}

/// Adds `scene`'s floor, if it has one, to its render over white
/// (`coverage`: the sketch's coverage layer at the render's size).
pub fn add_to(render: &mut RgbImage, scene: &Scene, coverage: &GrayImage) {
    if let Some(f) = floor(scene) {
        composite(render, &f, coverage);
    }
}

/// Adds the floor to a render over white, in linear light as the teacher's
/// pixel filter blends: a pixel whose atoms cover a fraction a of it swaps
/// (1 − a) of the white behind them for the floor's radiance, clipped at
/// white as the teacher's levels step clips.
pub fn composite(render: &mut RgbImage, floor: &Floor, coverage: &GrayImage) {
    let lut: Vec<f32> = (0..=255u8).map(srgb_linear).collect();
    for ((px, &f), &a) in render
        .as_mut()
        .chunks_exact_mut(3)
        .zip(&floor.radiance)
        .zip(coverage.as_raw())
    {
        if f == 1.0 || a == 255 {
            continue;
        }
        let behind = (255 - a) as f32 / 255.0 * (f - 1.0);
        for v in px {
            *v = srgb_byte(lut[*v as usize] + behind);
        }
    }
}

/// How many directions sample a source of this much radiance.
fn samples(radiance: f32) -> usize {
    ((radiance / MAX_SAMPLE_SHARE).ceil() as usize).max(MIN_SAMPLES)
}

/// `n` directions spread evenly over a sun's disc of angular radius
/// atan(`tan_half`) around `centre`.
fn sun_disc(centre: Vec3, tan_half: f32, n: usize) -> impl Iterator<Item = Vec3> {
    let (e1, e2) = centre.any_orthonormal_pair();
    vogel_disc(n).map(move |(x, y)| (centre + tan_half * (x * e1 + y * e2)).normalize())
}

/// `n` points spread evenly over the unit disc (Vogel's golden-angle
/// spiral): deterministic, so a scene's floor is always the same.
fn vogel_disc(n: usize) -> impl Iterator<Item = (f32, f32)> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n).map(move |k| {
        let r = ((k as f32 + 0.5) / n as f32).sqrt();
        let (s, c) = (k as f32 * golden).sin_cos();
        (r * c, r * s)
    })
}

/// The atoms seen from a sun: a grid of cells over the plane perpendicular
/// to its direction, set where an atom's disc covers the cell's centre.
#[derive(Default)]
struct ShadowMap {
    cells: Vec<bool>,
    nx: usize,
    ny: usize,
    e1: Vec3,
    e2: Vec3,
    origin: (f32, f32),
    cell: f32,
}

impl ShadowMap {
    fn draw(&mut self, atoms: &[SceneAtom], dir: Vec3) {
        let (e1, e2) = dir.any_orthonormal_pair();
        let (mut amin, mut amax, mut bmin, mut bmax) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
        for at in atoms {
            let (a, b) = (at.pos.dot(e1), at.pos.dot(e2));
            amin = amin.min(a - at.radius);
            amax = amax.max(a + at.radius);
            bmin = bmin.min(b - at.radius);
            bmax = bmax.max(b + at.radius);
        }
        let cell = ((amax - amin).max(bmax - bmin) / MAP_CELLS).max(MIN_CELL);
        let nx = ((amax - amin) / cell) as usize + 1;
        let ny = ((bmax - bmin) / cell) as usize + 1;
        *self = ShadowMap {
            cells: std::mem::take(&mut self.cells),
            nx,
            ny,
            e1,
            e2,
            origin: (amin, bmin),
            cell,
        };
        self.cells.clear();
        self.cells.resize(nx * ny, false);
        for at in atoms {
            // Cell (i, j) has its centre at origin + (i + ½, j + ½)·cell.
            let a = (at.pos.dot(e1) - amin) / cell - 0.5;
            let b = (at.pos.dot(e2) - bmin) / cell - 0.5;
            let r = at.radius / cell;
            let j0 = (b - r).ceil().max(0.0) as usize;
            let j1 = ((b + r).floor() as usize).min(ny - 1);
            for j in j0..=j1 {
                let dy = j as f32 - b;
                let half = (r * r - dy * dy).max(0.0).sqrt();
                let i0 = (a - half).ceil().max(0.0) as usize;
                let i1 = (a + half).floor();
                if i1 < i0 as f32 {
                    continue;
                }
                let i1 = (i1 as usize).min(nx - 1);
                self.cells[j * nx + i0..=j * nx + i1].fill(true);
            }
        }
    }

    /// The indices i < n whose points `start + i·step` may fall on the map
    /// (a superset by a pixel at each end; `blocks` checks each exactly).
    fn crossing(&self, start: Vec3, step: Vec3, n: usize) -> std::ops::Range<usize> {
        let mut lo = 0.0f32;
        let mut hi = n as f32;
        let axes = [
            (self.e1, self.origin.0, self.nx),
            (self.e2, self.origin.1, self.ny),
        ];
        for (axis, origin, len) in axes {
            let x0 = (start.dot(axis) - origin) / self.cell;
            let dx = step.dot(axis) / self.cell;
            if dx.abs() < 1e-12 {
                if x0 < 0.0 || x0 >= len as f32 {
                    return 0..0;
                }
                continue;
            }
            // 0 ≤ x0 + i·dx < len
            let (a, b) = ((0.0 - x0) / dx, (len as f32 - x0) / dx);
            lo = lo.max(a.min(b) - 1.0);
            hi = hi.min(a.max(b) + 1.0);
        }
        if hi <= lo {
            return 0..0;
        }
        (lo.max(0.0) as usize)..(hi.min(n as f32).max(0.0) as usize)
    }

    /// Whether the line from floor point `p` towards the sun meets an atom
    /// (every atom is above the floor, so it is on the sun's side).
    #[inline]
    fn blocks(&self, p: Vec3) -> bool {
        let a = (p.dot(self.e1) - self.origin.0) / self.cell;
        let b = (p.dot(self.e2) - self.origin.1) / self.cell;
        if a < 0.0 || b < 0.0 {
            return false;
        }
        let (i, j) = (a as usize, b as usize);
        i < self.nx && j < self.ny && self.cells[j * self.nx + i]
    }
}

/// An 8-bit sRGB value as linear light.
fn srgb_linear(v: u8) -> f32 {
    let s = v as f32 / 255.0;
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear radiance (1 = white) to an 8-bit sRGB value, as the teacher's
/// `composite_over_white` (clipped, rounded).
fn srgb_byte(lin: f32) -> u8 {
    let x = lin.clamp(0.0, 1.0);
    let s = if x <= 0.003_130_8 {
        x * 12.92
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{ElementClass, Projection};
    use crate::structure::Element;
    use crate::viewport::Viewport;

    fn scene(size: u32, spheres: &[(Vec3, f32)]) -> Scene {
        Scene {
            projection: Projection::new(size),
            atoms: spheres
                .iter()
                .enumerate()
                .map(|(k, &(pos, radius))| SceneAtom {
                    pos,
                    radius,
                    element: Element::new("C").unwrap(),
                    class: ElementClass::of("C"),
                    index: k as u32,
                })
                .collect(),
            d_max: 0.0,
            atoms_total: spheres.len(),
            atoms_off_canvas: 0,
            viewport: Viewport::default(),
        }
    }

    #[test]
    fn rig_parses_and_the_lit_floor_is_white() {
        let rig = &*RIG;
        assert_eq!(rig.lights.len(), 3);
        assert!(
            rig.lights
                .iter()
                .all(|l| l.angle_deg > 0.0 && l.strength > 0.0)
        );
        // A floor far from the only atom, lit by every sun: over-exposed.
        let s = scene(64, &[(Vec3::new(0.0, 30.0, 200.0), 1.0)]);
        let img = floor(&s).expect("the camera is above the floor").to_gray();
        assert_eq!(img.get_pixel(2, 62).0[0], 255);
    }

    #[test]
    fn no_floor_when_the_camera_is_below_it_or_nothing_is_drawn() {
        // Atoms well above the camera's eye line: the floor would be above the camera.
        let s = scene(64, &[(Vec3::new(0.0, -20.0, 100.0), 2.0)]);
        assert!(floor(&s).is_none());
        assert!(floor(&scene(64, &[])).is_none());
    }

    #[test]
    fn the_shadow_falls_below_the_molecule_away_from_the_key_light() {
        // A ball of atoms at the centre: the key light comes from the upper
        // left and the front, so the shadow falls down, right and back.
        let mut spheres = Vec::new();
        for x in -4..=4 {
            for y in -4..=4 {
                for z in -4..=4 {
                    let p = Vec3::new(x as f32, y as f32, z as f32) * 2.0;
                    if p.length() <= 8.0 {
                        spheres.push((p + Vec3::new(0.0, 0.0, 80.0), 1.7));
                    }
                }
            }
        }
        let s = scene(256, &spheres);
        let img = floor(&s).unwrap().to_gray();
        let dark: Vec<(u32, u32, u8)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[0] < 250)
            .map(|(x, y, p)| (x, y, p.0[0]))
            .collect();
        assert!(!dark.is_empty(), "no shadow");
        let n = dark.len() as f32;
        let mean_x = dark.iter().map(|d| d.0 as f32).sum::<f32>() / n;
        let mean_y = dark.iter().map(|d| d.1 as f32).sum::<f32>() / n;
        let (u, v) = s.projection.project(Vec3::new(0.0, 0.0, 80.0));
        assert!(
            mean_y > v,
            "shadow centre row {mean_y} not below the ball's {v}"
        );
        assert!(
            mean_x > u,
            "shadow centre column {mean_x} not right of the ball's {u}"
        );
        // The core hides the key sun: it keeps at most emission + sky + fill
        // + rim, and at least the emission (every sun and the sky hidden).
        let rig = &*RIG;
        let share = |l: &Light| {
            let from = Vec3::from(l.from).normalize();
            rig.floor_albedo / std::f32::consts::PI * l.strength * from.y.max(0.0)
        };
        let ambient = rig.floor_emission;
        let key_hidden = ambient
            + rig.floor_albedo * rig.chalk_world_strength
            + rig.lights[1..].iter().map(share).sum::<f32>();
        let darkest = dark.iter().map(|d| d.2).min().unwrap();
        let (lo, hi) = (
            srgb_byte(ambient / rig.white_level),
            srgb_byte(key_hidden / rig.white_level),
        );
        assert!(
            (lo..=hi).contains(&darkest),
            "darkest floor pixel {darkest}, expected {lo}..={hi}"
        );
        // Soft: the penumbra has intermediate greys.
        let greys: std::collections::BTreeSet<u8> = dark.iter().map(|d| d.2).collect();
        assert!(greys.len() > 8, "only {} grey levels", greys.len());
    }

    #[test]
    fn a_row_crosses_the_map_wherever_it_is_blocked() {
        // `crossing` only trims the work: every blocked point of a row lies in its range.
        let spheres: Vec<(Vec3, f32)> = (0..40)
            .map(|k| {
                let t = k as f32 * 0.7;
                (
                    Vec3::new(6.0 * t.cos(), 3.0 * t.sin(), 60.0 + 5.0 * (t * 1.3).sin()),
                    1.8,
                )
            })
            .collect();
        let s = scene(128, &spheres);
        let mut map = ShadowMap::default();
        let mut blocked = 0;
        for dir in [
            Vec3::new(0.5, -1.0, -0.7),
            Vec3::new(-1.0, -0.1, -0.6),
            Vec3::new(0.0, -1.0, 0.0),
        ] {
            map.draw(&s.atoms, dir.normalize());
            for depth in [20.0f32, 60.0, 200.0] {
                let start = Vec3::new(-64.0 / 90.0 * depth, 12.0, depth);
                let step = Vec3::new(depth / 90.0, 0.0, 0.0);
                let range = map.crossing(start, step, 128);
                for i in 0..128 {
                    if map.blocks(start + step * i as f32) {
                        assert!(range.contains(&i), "{i} blocked outside {range:?}");
                        blocked += 1;
                    }
                }
            }
        }
        assert!(
            blocked > 20,
            "only {blocked} blocked points: the test tests nothing"
        );
    }

    #[test]
    fn a_coarse_grid_resamples_bilinearly_between_pixel_centres() {
        // Grid pixels 0 and 1 each span two image pixels; centres at 1 and 3.
        let grid = [0.0, 1.0, 0.0, 1.0];
        let row = [0.0, 0.25, 0.75, 1.0];
        let img = resample(&grid, 2, 4, 2);
        for y in 0..4 {
            assert_eq!(img[y * 4..][..4], row);
        }
        // Large images are computed on the coarse grid: the same shadow.
        let spheres: Vec<(Vec3, f32)> = (0..60)
            .map(|k| {
                (
                    Vec3::new((k % 6) as f32 * 2.0 - 5.0, (k / 6) as f32 - 5.0, 80.0),
                    1.7,
                )
            })
            .collect();
        let (small, large) = (scene(512, &spheres), scene(1024, &spheres));
        let (a, b) = (floor(&small).unwrap(), floor(&large).unwrap());
        let dark = |f: &Floor| f.radiance.iter().filter(|&&r| r < 0.99).count();
        let (na, nb) = (dark(&a) as f32, dark(&b) as f32);
        assert!(
            na > 100.0 && (nb / na - 4.0).abs() < 0.2,
            "shadow of {na} px at 512², {nb} at 1024²"
        );
    }

    #[test]
    fn composite_swaps_the_uncovered_white_for_the_floor() {
        let mut render = RgbImage::from_pixel(4, 1, image::Rgb([200, 210, 220]));
        for x in 1..4 {
            render.put_pixel(x, 0, image::Rgb([255, 255, 255]));
        }
        // Covered; uncovered in shadow; uncovered on the over-exposed lit
        // floor; half covered over the shadow.
        let floor = Floor {
            size: 4,
            radiance: vec![0.5, 0.5, 1.4, 0.5],
        };
        let coverage = GrayImage::from_raw(4, 1, vec![255, 0, 0, 128]).unwrap();
        composite(&mut render, &floor, &coverage);
        assert_eq!(render.get_pixel(0, 0).0, [200, 210, 220]);
        assert_eq!(render.get_pixel(1, 0).0, [srgb_byte(0.5); 3]);
        assert_eq!(render.get_pixel(2, 0).0, [255; 3]);
        let half = srgb_byte(1.0 - 0.5 * 127.0 / 255.0);
        assert_eq!(render.get_pixel(3, 0).0, [half; 3]);
        assert_eq!(srgb_byte(srgb_linear(93)), 93);
    }
}
