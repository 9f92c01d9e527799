//! Criterion benchmark of the semi-global matcher alone (no I/O): a textured 450x375 pair
//! (Middlebury cones' size), 64 disparities, SGM defaults, per path set, instruction set and
//! thread count (the scalar reference is left out: seconds per frame). Reports elements =
//! pixel-disparities. The peer comparison (OpenCV StereoSGBM on the 53 ground-truth pairs)
//! is `scripts/compare_sgbm.py`; its figures are in `docs/sgm.md`.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use parallax_image::{GrayImage, Image};
use parallax_matcher::{DisparityMatcher, MatcherParams, SemiGlobalMatcher, SgmPaths, Simd};

#[path = "../tests/common/mod.rs"]
mod common;
use common::{shifted, xorshift_bytes};

const WIDTH: usize = 450;
const HEIGHT: usize = 375;
const RANGE: usize = 64;
const SHIFT_PX: usize = 17;
/// Per-benchmark measurement and warm-up time (keeps the whole run near a minute).
const MEASURE: Duration = Duration::from_secs(2);
const WARM_UP: Duration = Duration::from_millis(300);

fn pair() -> (GrayImage, GrayImage) {
    let raw = xorshift_bytes(WIDTH * HEIGHT, 0x2545_F491_4F6C_DD1D);
    let left = Image::from_fn(WIDTH, HEIGHT, |x, y| raw[y * WIDTH + x]);
    let right = shifted(&left, SHIFT_PX);
    (left, right)
}

fn bench(c: &mut Criterion) {
    let (left, right) = pair();
    let mut g = c.benchmark_group("sgm_450x375_64d");
    g.throughput(Throughput::Elements((WIDTH * HEIGHT * RANGE) as u64));
    g.sample_size(10);
    g.measurement_time(MEASURE);
    g.warm_up_time(WARM_UP);
    for paths in [SgmPaths::Paths5, SgmPaths::Paths8] {
        for simd in [Simd::Portable, Simd::Avx2, Simd::Avx512] {
            if !simd.is_supported() {
                continue;
            }
            for threads in [1usize, 2] {
                let mut p = MatcherParams::sgm();
                p.disparity_range = RANGE;
                p.threads = threads;
                p.sgm.paths = paths;
                let Ok(mut m) = SemiGlobalMatcher::with_simd(p, simd) else {
                    continue;
                };
                let mut out = Image::new(WIDTH, HEIGHT, 0.0f32);
                g.bench_function(format!("{paths:?}/{simd:?}/threads{threads}"), |b| {
                    b.iter(|| m.compute_into(&left, &right, &mut out))
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
