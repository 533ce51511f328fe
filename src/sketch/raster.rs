//! The band driver: bins atoms by the bands of rows they touch, paints
//! the bands in parallel (each sorted front to back) and paints one
//! atom's disc into a band.

use image::{GrayImage, RgbImage};
use rayon::prelude::*;

use super::canvas::{BAND_ROWS, Canvas};
use super::disc::{
    self, Disc, EDGE_HALF_WIDTH, ProjectedAtom, REACH_PAST_RADIUS, coverage, square_or_never,
};
use super::encoding::DepthScale;
use super::surface::{self, SurfaceBand};
use super::{Layers, Sketch, SketchMode};
use crate::scene::Scene;

/// Floor and ceiling clamped to [0, size]. The casts saturate, and so does
/// the step to the next integer: a coordinate beyond ±2³¹ (a disc far off
/// the canvas, or one of infinite radius) clamps to the edge it lies past
/// instead of overflowing (NaN gives 0).
#[inline(always)]
fn floor_clamped(v: f32, size: usize) -> usize {
    let t = v as i32;
    let f = if (t as f32) > v {
        t.saturating_sub(1)
    } else {
        t
    };
    f.clamp(0, size as i32) as usize
}

#[inline(always)]
fn ceil_clamped(v: f32, size: usize) -> usize {
    let t = v as i32;
    let c = if (t as f32) < v {
        t.saturating_add(1)
    } else {
        t
    };
    c.clamp(0, size as i32) as usize
}

/// Pixel range [lo, hi) whose centres x + 0.5 lie within `half_width` of
/// `cx`, clipped to the canvas (empty when lo ≥ hi).
#[inline(always)]
fn pixel_span(cx: f32, half_width: f32, size: usize) -> (usize, usize) {
    let lo = ceil_clamped(cx - half_width - 0.5, size);
    // floor(v) + 1: the first pixel past the range.
    let hi = floor_clamped(cx + half_width + 0.5, size);
    (lo, hi)
}

/// Atom indices grouped by band (counting sort, input order within a
/// band); an atom is listed in every band its footprint may touch.
struct BandBins {
    /// Band b's atoms are `atoms[start[b]..start[b + 1]]`.
    start: Vec<u32>,
    atoms: Vec<u32>,
}

impl BandBins {
    fn new(atoms: &[ProjectedAtom], size: usize, band_count: usize) -> BandBins {
        let bands_touched = |a: &ProjectedAtom| {
            let reach = a.radius_px + REACH_PAST_RADIUS;
            let y0 = floor_clamped(a.v - reach, size);
            let y1 = ceil_clamped(a.v + reach, size);
            (y0 / BAND_ROWS, y1.div_ceil(BAND_ROWS))
        };
        let mut start = vec![0u32; band_count + 1];
        for a in atoms {
            let (first, end) = bands_touched(a);
            for band in first..end {
                start[band + 1] += 1;
            }
        }
        for band in 0..band_count {
            start[band + 1] += start[band];
        }
        let mut next_slot = start.clone();
        let mut binned = vec![0u32; start[band_count] as usize];
        for (i, a) in atoms.iter().enumerate() {
            let (first, end) = bands_touched(a);
            for band in first..end {
                binned[next_slot[band] as usize] = i as u32;
                next_slot[band] += 1;
            }
        }
        BandBins {
            start,
            atoms: binned,
        }
    }

    fn band(&self, band: usize) -> &[u32] {
        &self.atoms[self.start[band] as usize..self.start[band + 1] as usize]
    }
}

/// One band's rows of each image drawn.
struct BandOut<'a> {
    full: &'a mut [u8],
    simple: Option<&'a mut [u8]>,
    coverage: Option<&'a mut [u8]>,
    /// Each group's mask.
    masks: Vec<&'a mut [u8]>,
    /// Which atom each pixel shows (`Surface3`'s creases).
    ids: Option<&'a mut [u32]>,
}

/// `buf` cut into `count` bands of `band_len` elements (all `None` without it).
fn bands<T>(buf: Option<&mut [T]>, band_len: usize, count: usize) -> Vec<Option<&mut [T]>> {
    match buf {
        Some(b) => b.chunks_mut(band_len).map(Some).collect(),
        None => (0..count).map(|_| None).collect(),
    }
}

/// Draws the scene's sketch and the layers asked for.
pub(super) fn draw(scene: &Scene, mode: SketchMode, layers: &Layers) -> Sketch {
    let size = scene.projection.size as usize;
    let group_count = layers.groups.map_or(0, |g| g.count);
    let simple = layers.simple || group_count > 0;
    let atoms = disc::project_atoms(scene, layers.groups.map(|g| g.of_atom));
    let scale = DepthScale::new(mode, scene.d_max, || {
        atoms
            .iter()
            .map(|a| a.depth - a.vdw)
            .fold(f32::INFINITY, f32::min)
    });
    let band_count = size.div_ceil(BAND_ROWS);
    let bins = BandBins::new(&atoms, size, band_count);

    let side = size as u32;
    let mut full_img = RgbImage::new(side, side);
    let mut simple_img = simple.then(|| RgbImage::new(side, side));
    let mut coverage_img = layers.coverage.then(|| GrayImage::new(side, side));
    let mut masks: Vec<GrayImage> = (0..group_count)
        .map(|_| GrayImage::new(side, side))
        .collect();
    let band_pixels = BAND_ROWS * size;
    // For each band, that band of every mask.
    let mut mask_bands: Vec<Vec<&mut [u8]>> = (0..band_count).map(|_| Vec::new()).collect();
    for mask in &mut masks {
        for (band, rows) in mask.chunks_mut(band_pixels).enumerate() {
            mask_bands[band].push(rows);
        }
    }
    let mut ids = mode.creases().then(|| vec![u32::MAX; size * size]);
    let outs: Vec<BandOut> = full_img
        .as_mut()
        .chunks_mut(band_pixels * 3)
        .zip(bands(
            simple_img.as_deref_mut(),
            band_pixels * 3,
            band_count,
        ))
        .zip(bands(coverage_img.as_deref_mut(), band_pixels, band_count))
        .zip(mask_bands)
        .zip(bands(ids.as_deref_mut(), band_pixels, band_count))
        .map(|((((full, simple), coverage), masks), ids)| BandOut {
            full,
            simple,
            coverage,
            masks,
            ids,
        })
        .collect();
    // Bands are independent: draw them in parallel, each worker reusing
    // its canvases.
    let surface = mode.is_surface();
    outs.into_par_iter().enumerate().for_each_init(
        || {
            (
                (!surface).then(|| Canvas::new(size, 0)),
                surface.then(|| SurfaceBand::new(size)),
                simple.then(|| Canvas::new(size, group_count)),
                Vec::new(),
            )
        },
        |(full, surface_band, simple_canvas, band_atoms), (band, mut out)| {
            let first_row = band * BAND_ROWS;
            let rows = (size - first_row).min(BAND_ROWS);
            if let Some(canvas) = simple_canvas.as_mut() {
                canvas.reset(first_row, rows);
            }
            // Front to back (nearest first). The stable radix sort keeps
            // input order among equal depths; sorting per band keeps it in
            // cache and in parallel.
            // Whole records are sorted, not indices, so drawing reads them
            // sequentially (random reads of a million atoms miss cache).
            band_atoms.clear();
            band_atoms.extend(bins.band(band).iter().map(|&i| atoms[i as usize]));
            radsort::sort_by_key(band_atoms, |a: &ProjectedAtom| a.depth);
            if let Some(full) = full.as_mut() {
                full.reset(first_row, rows);
                for a in band_atoms.iter() {
                    let disc = Disc::new(a, scale, mode);
                    paint_disc(&disc, a.group, full, simple_canvas.as_mut());
                }
                full.write_into(out.full);
                if let Some(o) = out.coverage {
                    full.write_coverage_into(o);
                }
            } else if let Some(sb) = surface_band.as_mut() {
                sb.reset(first_row, rows, band_atoms);
                let rows_of_band = (first_row, rows, size);
                for (k, a) in band_atoms.iter().enumerate() {
                    let simple = simple_canvas
                        .as_mut()
                        .map(|c| (c, Disc::new(a, scale.linear(), mode)));
                    paint_surface_atom(k as u32, a, sb, simple, rows_of_band);
                }
                sb.write_into(band_atoms, scale, out.full, out.coverage);
                if let Some(ids) = out.ids {
                    sb.write_ids_into(band_atoms, ids);
                }
            }
            if let Some(canvas) = simple_canvas.as_ref() {
                if let Some(o) = out.simple {
                    canvas.write_into(o);
                }
                canvas.write_groups_into(&mut out.masks);
            }
        },
    );
    if let Some(ids) = &ids {
        surface::draw_creases(&atoms, ids, size, scale, full_img.as_mut());
    }
    Sketch {
        full: full_img,
        simple: simple_img,
        coverage: coverage_img,
        masks,
    }
}

/// Rows [y0, y1) (within the band of rows [first_row, first_row + rows))
/// and columns [x0, x1) of the box around a footprint of radius `outer`
/// centred at (cx, cy).
#[inline(always)]
fn footprint_box(
    cx: f32,
    cy: f32,
    outer: f32,
    (first_row, rows, width): (usize, usize, usize),
) -> (usize, usize, usize, usize) {
    let band_end = first_row + rows;
    (
        floor_clamped(cy - outer, band_end).max(first_row),
        ceil_clamped(cy + outer, band_end).max(first_row),
        floor_clamped(cx - outer, width),
        ceil_clamped(cx + outer, width),
    )
}

/// Paints one atom's part within the current band; `group` is its
/// selection group (0: none), credited in the simple canvas.
fn paint_disc(disc: &Disc, group: u8, full: &mut Canvas, mut simple: Option<&mut Canvas>) {
    let width = full.width;
    let (outer, solid) = disc.outer_and_solid_radius();
    let band = (full.first_row, full.rows, width);
    let (y0, y1, x0, x1) = footprint_box(disc.cx, disc.cy, outer, band);
    let simple_hidden = simple.as_ref().is_none_or(|c| c.all_opaque(x0, x1, y0, y1));
    if simple_hidden && full.all_opaque(x0, x1, y0, y1) {
        return;
    }
    let outer_sq = outer * outer;
    let solid_sq = square_or_never(solid);
    let zones = disc.flat_zones();
    let [red, green, _] = disc.colors[0];
    for y in y0..y1 {
        let dy = y as f32 + 0.5 - disc.cy;
        let dy_sq = dy * dy;
        if dy_sq >= outer_sq {
            continue;
        }
        let (lo, hi) = pixel_span(disc.cx, (outer_sq - dy_sq).sqrt(), width);
        // Only open (not yet opaque) pixels are visited; each is shaded as
        // solid inside the solid radius and with the full edge layers
        // outside.
        let row = y - full.first_row;
        full.for_each_open(row, lo, hi, |full: &mut Canvas, x: usize| {
            let dx = x as f32 + 0.5 - disc.cx;
            let dist_sq = dx * dx + dy_sq;
            if dist_sq <= solid_sq {
                let blue = disc.solid_blue(dist_sq, &zones);
                full.add_under(x, row, [red, green, blue], 1.0);
            } else {
                let (color, alpha) = disc.composite_layers(dist_sq.sqrt());
                full.add_under(x, row, color, alpha);
            }
        });
        if let Some(canvas) = simple.as_deref_mut() {
            paint_simple_row(disc, group, canvas, row, (lo, hi), dy_sq);
        }
    }
}

/// The simple variant's part of band row `row`: the largest disc, over
/// the pixels [lo, hi) of its footprint.
#[inline(always)]
fn paint_simple_row(
    disc: &Disc,
    group: u8,
    canvas: &mut Canvas,
    row: usize,
    (lo, hi): (usize, usize),
    dy_sq: f32,
) {
    canvas.for_each_open(row, lo, hi, |canvas: &mut Canvas, x: usize| {
        let dx = x as f32 + 0.5 - disc.cx;
        let alpha = coverage(disc.radii[0], (dx * dx + dy_sq).sqrt());
        let shown = canvas.add_under(x, row, disc.colors[0].map(|v| v * alpha), alpha);
        if group != 0 {
            canvas.credit(x, row, group, shown);
        }
    });
}

/// `Surface`: atom `k` of the band into the depth-tested full band, and
/// its largest disc into the simple canvas (with the atom's `Disc`) as
/// the other modes draw it.
fn paint_surface_atom(
    k: u32,
    atom: &ProjectedAtom,
    band: &mut SurfaceBand,
    simple: Option<(&mut Canvas, Disc)>,
    (first_row, rows, width): (usize, usize, usize),
) {
    let outer = atom.radius_px + EDGE_HALF_WIDTH;
    let (y0, y1, x0, x1) = footprint_box(atom.u, atom.v, outer, (first_row, rows, width));
    let span = |y: usize| {
        let dy = y as f32 + 0.5 - atom.v;
        pixel_span(atom.u, (outer * outer - dy * dy).max(0.0).sqrt(), width)
    };
    band.add(k, atom, (y0..y1, (x0, x1)), span);
    if let Some((canvas, disc)) = simple {
        if canvas.all_opaque(x0, x1, y0, y1) {
            return;
        }
        let outer_sq = outer * outer;
        for y in y0..y1 {
            let dy = y as f32 + 0.5 - disc.cy;
            let dy_sq = dy * dy;
            if dy_sq < outer_sq {
                paint_simple_row(&disc, atom.group, canvas, y - first_row, span(y), dy_sq);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_and_ceil_clamp_every_float() {
        assert_eq!((floor_clamped(3.7, 64), ceil_clamped(3.2, 64)), (3, 4));
        assert_eq!((floor_clamped(-0.5, 64), ceil_clamped(-0.5, 64)), (0, 0));
        // Past ±2³¹ (fuzz/regressions/sketch/ceil-clamped-overflow): the
        // edge it lies past, not an overflow (wrapping gave 0 for +3e9).
        for v in [3.0e9, f32::MAX, f32::INFINITY] {
            assert_eq!((floor_clamped(v, 64), ceil_clamped(v, 64)), (64, 64));
            assert_eq!((floor_clamped(-v, 64), ceil_clamped(-v, 64)), (0, 0));
        }
        assert_eq!(
            (floor_clamped(f32::NAN, 64), ceil_clamped(f32::NAN, 64)),
            (0, 0)
        );
    }
}
