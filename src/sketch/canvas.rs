//! One band of image rows in floating point, composited front to back,
//! with a bit per pixel marking the pixels that are already opaque, and
//! that bitmask (`PixelBits`), which `surface.rs` uses for settled pixels.

use super::encoding::MAX_LEVEL;

/// Rows per band. The image is drawn one band at a time so the band's
/// float canvas (16 bytes a pixel: 1 MiB at 1024 px wide) stays in cache.
pub(super) const BAND_ROWS: usize = 64;
/// Remaining transmittance under which a pixel counts as opaque: whatever
/// lies behind could change it by less than half a level.
const OPAQUE_BELOW: f32 = 0.5 / MAX_LEVEL;
/// Pixels per word of the opacity bitmask.
pub(super) const WORD_BITS: usize = u64::BITS as usize;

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
    /// Set once a pixel is opaque.
    opaque: PixelBits,
    /// Per selection group tracked (one plane of the band each), the
    /// visible coverage credited to it: what of each pixel the group's
    /// atoms cover in front of everything else.
    group_cover: Vec<f32>,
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

/// A bit per pixel of a band, set once what is drawn later no longer
/// counts there (an opaque pixel: less than half a level; a settled
/// surface: nothing), so that finished runs are skipped a word at a time.
pub(super) struct PixelBits {
    words_per_row: usize,
    /// Bit x of row y: pixel (x, y) of the band.
    words: Vec<u64>,
}

impl PixelBits {
    pub(super) fn new(width: usize) -> PixelBits {
        let words_per_row = width.div_ceil(WORD_BITS);
        PixelBits {
            words_per_row,
            words: vec![0; words_per_row * BAND_ROWS],
        }
    }

    pub(super) fn clear(&mut self) {
        self.words.fill(0);
    }

    #[inline(always)]
    pub(super) fn set(&mut self, row: usize, x: usize) {
        self.words[row * self.words_per_row + x / WORD_BITS] |= 1u64 << (x % WORD_BITS);
    }

    /// Whether every pixel of the half-open box (band rows) is set.
    pub(super) fn all_set(&self, x0: usize, x1: usize, row0: usize, row1: usize) -> bool {
        if x0 >= x1 {
            return true;
        }
        (row0..row1).all(|row| {
            let words = &self.words[row * self.words_per_row..];
            (x0 / WORD_BITS..=(x1 - 1) / WORD_BITS).all(|w| {
                let want = word_mask(w, x0, x1);
                words[w] & want == want
            })
        })
    }

    /// The words of a row that hold pixels [lo, hi) (lo < hi).
    #[inline(always)]
    pub(super) fn words(lo: usize, hi: usize) -> std::ops::RangeInclusive<usize> {
        lo / WORD_BITS..=(hi - 1) / WORD_BITS
    }

    /// The pixels [a, b) of word `w` of band row `row` from the first to
    /// the last one in [lo, hi) that is not set; `None` when all are set.
    #[inline(always)]
    pub(super) fn unset_extent(
        &self,
        row: usize,
        w: usize,
        lo: usize,
        hi: usize,
    ) -> Option<(usize, usize)> {
        let open = !self.words[row * self.words_per_row + w] & word_mask(w, lo, hi);
        (open != 0).then(|| {
            let base = w * WORD_BITS;
            (
                base + open.trailing_zeros() as usize,
                base + WORD_BITS - open.leading_zeros() as usize,
            )
        })
    }

    /// Sets the pixels of word `w` of band row `row` whose bits are set in
    /// `bits` (bit i: pixel w·64 + i).
    #[inline(always)]
    pub(super) fn set_word(&mut self, row: usize, w: usize, bits: u64) {
        self.words[row * self.words_per_row + w] |= bits;
    }

    /// The pixels of word `w` of band row `row` in [lo, hi) that are not
    /// set, as they stand now.
    #[inline(always)]
    pub(super) fn unset(
        &self,
        row: usize,
        w: usize,
        lo: usize,
        hi: usize,
    ) -> impl Iterator<Item = usize> + use<> {
        let mut open = !self.words[row * self.words_per_row + w] & word_mask(w, lo, hi);
        std::iter::from_fn(move || {
            (open != 0).then(|| {
                let x = w * WORD_BITS + open.trailing_zeros() as usize;
                open &= open - 1;
                x
            })
        })
    }
}

impl Canvas {
    /// A canvas `width` pixels wide that tracks `groups` selection groups.
    pub(super) fn new(width: usize, groups: usize) -> Canvas {
        Canvas {
            width,
            first_row: 0,
            rows: 0,
            color: vec![[0.0; 3]; width * BAND_ROWS],
            transmittance: vec![1.0; width * BAND_ROWS],
            opaque: PixelBits::new(width),
            group_cover: vec![0.0; width * BAND_ROWS * groups],
        }
    }

    /// Clears the canvas for image rows [first_row, first_row + rows).
    pub(super) fn reset(&mut self, first_row: usize, rows: usize) {
        self.first_row = first_row;
        self.rows = rows;
        self.color.fill([0.0; 3]);
        self.transmittance.fill(1.0);
        self.opaque.clear();
        self.group_cover.fill(0.0);
    }

    /// Adds a layer with premultiplied colour `premultiplied` and coverage
    /// `alpha` under pixel `x` of band row `row`; returns how much of the
    /// pixel the layer shows in (its coverage times what is still open).
    #[inline(always)]
    pub(super) fn add_under(
        &mut self,
        x: usize,
        row: usize,
        premultiplied: [f32; 3],
        alpha: f32,
    ) -> f32 {
        let i = row * self.width + x;
        let t = self.transmittance[i];
        if alpha <= 0.0 {
            return 0.0;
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
            self.opaque.set(row, x);
        } else {
            self.transmittance[i] = rest;
        }
        t * alpha
    }

    /// Credits `shown` (what [`Canvas::add_under`] returned) of pixel `x`
    /// of band row `row` to selection group `group` (1-based).
    #[inline(always)]
    pub(super) fn credit(&mut self, x: usize, row: usize, group: u8, shown: f32) {
        let plane = (group as usize - 1) * self.width * BAND_ROWS;
        self.group_cover[plane + row * self.width + x] += shown;
    }

    /// Whether every pixel of the half-open box (image coordinates, rows
    /// within the band) is already opaque.
    pub(super) fn all_opaque(&self, x0: usize, x1: usize, y0: usize, y1: usize) -> bool {
        let (row0, row1) = (y0 - self.first_row, y1 - self.first_row);
        self.opaque.all_set(x0, x1, row0, row1)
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
        for w in PixelBits::words(lo, hi) {
            for x in self.opaque.unset(row, w, lo, hi) {
                f(self, x);
            }
        }
    }

    /// Writes the band into its rows of the image (background black),
    /// rounding once.
    pub(super) fn write_into(&self, out: &mut [u8]) {
        // A flat loop over channels, so that it vectorises.
        for (o, v) in out.iter_mut().zip(self.color.as_flattened()) {
            *o = to_byte(*v);
        }
    }

    /// Writes the band's coverage, 1 − transmittance, as bytes (255 =
    /// covered), rounding once.
    pub(super) fn write_coverage_into(&self, out: &mut [u8]) {
        for (o, t) in out.iter_mut().zip(&self.transmittance) {
            *o = to_byte((1.0 - t) * MAX_LEVEL);
        }
    }

    /// Writes each group's coverage as bytes into its band of `out[g]`,
    /// rounding once.
    pub(super) fn write_groups_into(&self, out: &mut [&mut [u8]]) {
        for (o, plane) in out
            .iter_mut()
            .zip(self.group_cover.chunks_exact(self.width * BAND_ROWS))
        {
            for (o, c) in o.iter_mut().zip(plane) {
                *o = to_byte(c * MAX_LEVEL);
            }
        }
    }
}

/// Rounds a level to a byte, clamped to [0, 255], in a form the compiler
/// vectorises (a saturating `as u8` does not; it was 20% of the sketch
/// time).
#[inline(always)]
pub(super) fn to_byte(v: f32) -> u8 {
    // max/min (not clamp) also map NaN to 0: always in range.
    #[allow(clippy::manual_clamp)]
    let x = (v + 0.5).max(0.0).min(MAX_LEVEL);
    // SAFETY: x is finite and within [0, 255], representable in i32.
    unsafe { x.to_int_unchecked::<i32>() as u8 }
}
