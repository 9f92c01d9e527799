//! The output side allocates nothing per frame once its buffers have grown: the disparity,
//! cloud and grid messages are filled in place and encoded into a reused buffer (counted by
//! a global allocator around frames 3..10).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use parallax_image::Image;
use parallax_ros::cdr::encode_into;
use parallax_ros::convert::{
    disparity_message_into, occupancy_grid_into, points2_into, DisparityRange, GROUND_FRAME_ID,
};
use parallax_ros::msg::{DisparityImage, Header, OccupancyGrid, PointCloud2, Time};
use parallax_stereo::RectifiedGeometry;
use parallax_terrain::{TerrainMapper, TerrainParams};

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

#[test]
fn frames_after_the_first_allocate_nothing_on_the_output_side() {
    let (w, h) = (64, 48);
    let geometry = RectifiedGeometry {
        width: w,
        height: h,
        f_px: 60.0,
        fy_px: 60.0,
        cx_px: 31.5,
        cy_px: 23.5,
        doffs_px: 0.0,
        baseline_m: 0.2,
    };
    let disparity = Image::from_fn(w, h, |x, y| {
        if (x + y) % 7 == 0 {
            f32::NAN
        } else {
            4.0 + y as f32 * 0.25
        }
    });
    let points: Vec<[f32; 3]> = (0..2000)
        .map(|i| {
            [
                (i % 40) as f32 * 0.1 - 2.0,
                1.0 + (i / 40) as f32 * 0.1,
                0.0,
            ]
        })
        .collect();
    let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
    let range = DisparityRange::of_search(0, 64);
    let header = Header {
        stamp: Time::default(),
        frame_id: "left".into(),
    };
    let (mut d, mut p, mut g) = (
        DisparityImage::default(),
        PointCloud2::default(),
        OccupancyGrid::default(),
    );
    let mut buffer = Vec::new();
    let mut counted = 0;
    for frame in 0..10 {
        let map = mapper.map(&points);
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        disparity_message_into(&disparity, &geometry, range, &header, &mut d);
        points2_into(&disparity, &geometry, &header, &mut p);
        occupancy_grid_into(map, Time::from_nanos(frame), GROUND_FRAME_ID, &mut g);
        encode_into(&d, &mut buffer).unwrap();
        encode_into(&p, &mut buffer).unwrap();
        encode_into(&g, &mut buffer).unwrap();
        let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
        if frame >= 3 {
            counted += n;
        }
    }
    assert_eq!(counted, 0, "allocations in frames 3..10");
    assert_eq!(d.image.data.len(), w * h * 4);
    assert_eq!(p.data.len(), w * h * 12);
    assert!(g.data.iter().any(|&c| c >= 0));
}
