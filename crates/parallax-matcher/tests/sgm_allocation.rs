//! Semi-global matching allocates nothing per frame once its buffers have grown, on one
//! thread and on a pool (bands of five and eight paths, memory strips), counted by a global
//! allocator over every thread. The pool's own job queue may take a block now and then
//! (crossbeam's injector, a block per 63 jobs); one box per band and frame would be dozens.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use parallax_image::{GrayImage, Image};
use parallax_matcher::{DisparityMatcher, MatcherParams, SemiGlobalMatcher, SgmPaths};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's layout contract is passed through unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const FRAMES: usize = 40;
const WARM: usize = 5;

fn pair(w: usize, h: usize, d: usize) -> (GrayImage, GrayImage) {
    let tex = |x: usize, y: usize| {
        let v = (x as u64).wrapping_mul(7919) ^ (y as u64).wrapping_mul(104_729);
        (v.wrapping_mul(2_654_435_761) >> 13) as u8
    };
    let left = Image::from_fn(w, h, tex);
    let right = Image::from_fn(w, h, |x, y| tex((x + d).min(w - 1), y));
    (left, right)
}

#[test]
fn frames_after_the_first_allocate_nothing_on_one_thread_or_a_pool() {
    let (l, r) = pair(160, 120, 6);
    // (threads, paths, memory bound: 0 = none; 160 x 32 lanes x 3 bytes x 70 rows: strips)
    let cases = [
        (1, SgmPaths::Paths8, 0),
        (2, SgmPaths::Paths8, 0),
        (2, SgmPaths::Paths5, 0),
        (4, SgmPaths::Paths5, 0),
        (2, SgmPaths::Paths8, 160 * 32 * 3 * 70),
    ];
    for (threads, paths, max_volume_bytes) in cases {
        let mut p = MatcherParams::sgm();
        p.disparity_range = 32;
        p.threads = threads;
        p.sgm.paths = paths;
        p.sgm.band_overlap_rows = 16;
        p.sgm.max_volume_bytes = max_volume_bytes;
        let mut m = SemiGlobalMatcher::new(p).unwrap();
        let mut out = Image::new(0, 0, 0.0f32);
        let mut before = 0;
        for k in 0..FRAMES {
            if k == WARM {
                before = ALLOCATIONS.load(Ordering::Relaxed);
            }
            m.compute_into(&l, &r, &mut out).unwrap();
        }
        let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert!(
            n <= 2,
            "{threads} threads, {paths:?}, bound {max_volume_bytes}: {n} allocations in {} frames",
            FRAMES - WARM
        );
        assert!(out.data().iter().filter(|v| v.is_finite()).count() > out.data().len() / 2);
    }
}
