//! One band of image rows in floating point, composited front to back,
//! with a bit per pixel marking the pixels that are already opaque.

use super::encoding::MAX_LEVEL;

/// Rows per band. The image is drawn one band at a time so the band's
/// float canvas (16 bytes a pixel: 1 MiB at 1024 px wide) stays in cache.
pub(super) const BAND_ROWS: usize = 64;
/// Remaining transmittance under which a pixel counts as opaque: whatever
/// lies behind could change it by less than half a level.
const OPAQUE_BELOW: f32 = 0.5 / MAX_LEVEL;
/// Pixels per word of the opacity bitmask.
const WORD_BITS: usize = u64::BITS as usize;

/// One band of the image, painted front to back: per pixel the
/// accumulated colour and the remaining transmittance. Compositing each
/// atom *under* what is already there is the same "over" operation as the
/// original's far-to-near painting (over is associative), but opaque
/// pixels need no more work, which is what makes deep and million-atom
/// scenes cheap: most atoms are hidden. A bit per pixel marks opacity, so
/// hidden runs are skipped a word at a time.
pub(super) struct Canvas {
    pub width: usize,
    /// First image row of the band, and its height.
    pub first_row: usize,
    pub rows: usize,
    color: Vec<[f32; 3]>,
    transmittance: Vec<f32>,
    /// Words of `opaque` per row.
    words_per_row: usize,
    /// Bit x of row y set once pixel (x, y) is opaque.
    opaque: Vec<u64>,
}

/// Bits of word `w` (pixels 64w .. 64w + 63) that fall in [lo, hi), for
/// lo / 64 ≤ w ≤ (hi − 1) / 64.
#[inline(always)]
fn word_mask(w: usize, lo: usize, hi: usize) -> u64 {
    let base = w * WORD_BITS;
    let start = lo.saturating_sub(base);
    let end = (hi - base).min(WORD_BITS);
    let upto = if end == WORD_BITS {
        u64::MAX
    } else {
        (1u64 << end) - 1
    };
    upto & (u64::MAX << start)
}

impl Canvas {
    pub(super) fn new(width: usize) -> Canvas {
        let words_per_row = width.div_ceil(WORD_BITS);
        Canvas {
            width,
            first_row: 0,
            rows: 0,
            color: vec![[0.0; 3]; width * BAND_ROWS],
            transmittance: vec![1.0; width * BAND_ROWS],
            words_per_row,
            opaque: vec![0; words_per_row * BAND_ROWS],
        }
    }

    /// Clears the canvas for image rows [first_row, first_row + rows).
    pub(super) fn reset(&mut self, first_row: usize, rows: usize) {
        self.first_row = first_row;
        self.rows = rows;
        self.color.fill([0.0; 3]);
        self.transmittance.fill(1.0);
        self.opaque.fill(0);
    }

    /// Adds a layer with premultiplied colour `premultiplied` and coverage
    /// `alpha` under pixel `x` of band row `row`.
    #[inline(always)]
    pub(super) fn add_under(&mut self, x: usize, row: usize, premultiplied: [f32; 3], alpha: f32) {
        let i = row * self.width + x;
        let t = self.transmittance[i];
        if alpha <= 0.0 {
            return;
        }
        let color = &mut self.color[i];
        for k in 0..3 {
            color[k] += t * premultiplied[k];
        }
        let rest = t * (1.0 - alpha);
        // Below half a grey level nothing behind can show: call it opaque
        // so the pixel can be skipped from now on.
        if rest < OPAQUE_BELOW {
            self.transmittance[i] = 0.0;
            self.opaque[row * self.words_per_row + x / WORD_BITS] |= 1u64 << (x % WORD_BITS);
        } else {
            self.transmittance[i] = rest;
        }
    }

    /// Whether every pixel of the half-open box (image coordinates, rows
    /// within the band) is already opaque.
    pub(super) fn all_opaque(&self, x0: usize, x1: usize, y0: usize, y1: usize) -> bool {
        let (row0, row1) = (y0 - self.first_row, y1 - self.first_row);
        if x0 >= x1 {
            return true;
        }
        (row0..row1).all(|row| {
            let words = &self.opaque[row * self.words_per_row..];
            (x0 / WORD_BITS..=(x1 - 1) / WORD_BITS).all(|w| {
                let want = word_mask(w, x0, x1);
                words[w] & want == want
            })
        })
    }

    /// Calls `f(canvas, x)` for the pixels of band row `row` in [lo, hi)
    /// that are not yet opaque, a word at a time from the opacity bits.
    #[inline(always)]
    pub(super) fn for_each_open(
        &mut self,
        row: usize,
        lo: usize,
        hi: usize,
        mut f: impl FnMut(&mut Canvas, usize),
    ) {
        if lo >= hi {
            return;
        }
        for w in lo / WORD_BITS..=(hi - 1) / WORD_BITS {
            let mut open = !self.opaque[row * self.words_per_row + w] & word_mask(w, lo, hi);
            while open != 0 {
                let x = w * WORD_BITS + open.trailing_zeros() as usize;
                open &= open - 1;
                f(self, x);
            }
        }
    }

    /// Writes the band into its rows of the image (background black),
    /// rounding once.
    pub(super) fn write_into(&self, out: &mut [u8]) {
        // A flat loop over channels so the compiler vectorises it (a
        // saturating `as u8` does not vectorise; it was 20% of the time).
        for (o, v) in out.iter_mut().zip(self.color.as_flattened()) {
            // max/min (not clamp) also map NaN to 0: always in range.
            #[allow(clippy::manual_clamp)]
            let x = (v + 0.5).max(0.0).min(MAX_LEVEL);
            // SAFETY: x is finite and within [0, 255], representable in i32.
            *o = unsafe { x.to_int_unchecked::<i32>() } as u8;
        }
    }
}
