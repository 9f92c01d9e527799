//! One band of rows, the work of one thread: its buffers, and the per-row pipeline
//! kernel → post (texture, uniqueness, left-right, sub-pixel) → edge refinement over the
//! prefiltered rows of the frame.

use std::ops::Range;

use crate::edges::{self, EdgeScratch};
use crate::geometry::Geometry;
use crate::kernel::{self, KernelScratch, RowPair};
use crate::post::{self, LrScratch, PostParams};
use crate::prefilter::PrefilterScratch;
use crate::simd::Simd;
use crate::texture;

/// Scratch of one band (one thread): the kernel's buffers, the texture sums, and the
/// scratch of the prefilter, the left-right check and edge refinement.
#[derive(Default)]
pub(crate) struct BandScratch {
    pub kernel: KernelScratch,
    /// Column texture sums and per-pixel texture of the row.
    pub htex: Vec<u16>,
    pub tex: Vec<u16>,
    pub prefilter: PrefilterScratch,
    pub lr: LrScratch,
    pub edges: EdgeScratch,
}

impl BandScratch {
    /// Sizes every buffer for `g` (allocates only when `g` grows).
    pub fn prepare(&mut self, g: &Geometry) {
        self.kernel.prepare(g);
        kernel::scratch::resize(&mut self.htex, g.columns(), 0);
        kernel::scratch::resize(&mut self.tex, g.width, 0);
        self.lr.prepare(g.width);
    }

    /// Heap bytes held.
    pub fn bytes(&self) -> usize {
        self.kernel.bytes()
            + 2 * (self.htex.capacity() + self.tex.capacity())
            + self.prefilter.bytes()
            + self.lr.bytes()
            + self.edges.bytes()
    }
}

/// Read-only inputs of one frame shared by all bands.
pub(crate) struct Frame<'a> {
    pub simd: Simd,
    pub g: &'a Geometry,
    pub height: usize,
    pub cap: u8,
    pub post: &'a PostParams,
    pub lpf: &'a [u8],
    pub rpf: &'a [u8],
}

impl Frame<'_> {
    fn row<'b>(&self, buf: &'b [u8], y: isize) -> &'b [u8] {
        let y = y.clamp(0, self.height as isize - 1) as usize;
        let s = self.g.stride();
        &buf[y * s..(y + 1) * s]
    }
}

/// One band of rows: column sums started from scratch (so any band split gives
/// the same integers), then one kernel step per row.
pub(crate) fn run_band(f: &Frame<'_>, rows: Range<usize>, s: &mut BandScratch, out: &mut [i16]) {
    let g = f.g;
    let rad = g.radius as isize;
    let y0 = rows.start as isize;
    s.kernel.hsad.fill(0);
    s.htex.fill(0);
    for yy in (y0 - 1 - rad)..=(y0 - 1 + rad) {
        let l = f.row(f.lpf, yy);
        kernel::add_row(f.simd, g, l, f.row(f.rpf, yy), &mut s.kernel.hsad);
        texture::texture_add_row(g, f.cap, l, &mut s.htex);
    }
    for (i, y) in rows.enumerate() {
        let (yn, yo) = (y as isize + rad, y as isize - rad - 1);
        let pair = RowPair {
            lnew: f.row(f.lpf, yn),
            rnew: f.row(f.rpf, yn),
            lold: f.row(f.lpf, yo),
            rold: f.row(f.rpf, yo),
        };
        kernel::match_row(f.simd, g, &pair, &mut s.kernel);
        texture::texture_row(
            f.simd,
            g,
            f.cap,
            pair.lnew,
            pair.lold,
            &mut s.htex,
            &mut s.tex,
        );
        post::finish_row(
            f.simd,
            g,
            f.post,
            &s.kernel.row,
            &s.tex,
            &mut s.lr,
            &mut out[i * g.width..(i + 1) * g.width],
        );
        if f.post.refine_edges {
            let evidence = edges::RowEvidence {
                hsad: &s.kernel.hsad,
                tex: &s.tex,
                left: [
                    f.row(f.lpf, y as isize - 1),
                    f.row(f.lpf, y as isize),
                    f.row(f.lpf, y as isize + 1),
                ],
                cap: f.cap,
            };
            edges::refine_row(
                f.simd,
                g,
                &evidence,
                &mut s.edges,
                &mut out[i * g.width..(i + 1) * g.width],
            );
        }
    }
}
