//! Criterion benchmark of the matcher alone (no I/O): a textured 741x500 pair,
//! 64 disparities, 9x9 window (the size quoted for StereoBM), per instruction set
//! and thread count. Reports elements = pixel-disparities.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use parallax_image::{GrayImage, Image};
use parallax_matcher::{BlockMatcher, DisparityMatcher, MatcherParams, Simd};

#[path = "../tests/common/mod.rs"]
mod common;
use common::{shifted, xorshift_bytes};

const WIDTH: usize = 741;
const HEIGHT: usize = 500;
const SHIFT_PX: usize = 17;
/// Per-benchmark measurement and warm-up time (keeps the whole run near a minute).
const MEASURE: Duration = Duration::from_secs(3);
const WARM_UP: Duration = Duration::from_millis(500);

fn pair() -> (GrayImage, GrayImage) {
    let raw = xorshift_bytes(WIDTH * HEIGHT, 0x9E37_79B9_7F4A_7C15);
    let left = Image::from_fn(WIDTH, HEIGHT, |x, y| raw[y * WIDTH + x]);
    let right = shifted(&left, SHIFT_PX);
    (left, right)
}

fn bench(c: &mut Criterion) {
    let (left, right) = pair();
    let mut g = c.benchmark_group("match_741x500_64d_9x9");
    g.throughput(Throughput::Elements((WIDTH * HEIGHT * 64) as u64));
    g.sample_size(10);
    g.measurement_time(MEASURE);
    g.warm_up_time(WARM_UP);
    for simd in [
        Simd::Scalar,
        Simd::Portable,
        Simd::Sse41,
        Simd::Avx2,
        Simd::Avx512,
    ] {
        if !simd.is_supported() {
            continue;
        }
        for threads in [1usize, 2] {
            let p = MatcherParams {
                threads,
                ..MatcherParams::default()
            };
            let Ok(mut m) = BlockMatcher::with_simd(p, simd) else {
                continue;
            };
            let mut out = Image::new(WIDTH, HEIGHT, 0.0f32);
            g.bench_function(format!("{simd:?}/threads{threads}"), |b| {
                b.iter(|| m.compute_into(&left, &right, &mut out))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
