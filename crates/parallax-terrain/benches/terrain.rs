//! Criterion benchmarks of the Stereo Mapper: binning (points/s), goodness (cells/s)
//! and a whole 320x240 frame mapped.
//!
//! `cargo bench -p parallax-terrain --bench terrain`

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use parallax_terrain::{TerrainMapper, TerrainParams};

#[path = "../tests/common/mod.rs"]
mod common;
use common::{frame_cloud, uniform};

/// `n` points spread uniformly over the default map (every point lands in a cell, in
/// random order: the cache-unfriendly case).
fn uniform_cloud(n: usize) -> Vec<[f32; 3]> {
    let mut rand = uniform(1);
    (0..n)
        .map(|_| [rand() * 8.0 - 4.0, rand() * 10.0, 0.1 * rand()])
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("terrain");
    let cloud = uniform_cloud(1_000_000);
    let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
    group.throughput(Throughput::Elements(cloud.len() as u64));
    group.bench_function("bin_points/uniform_1M_in_map", |b| {
        b.iter(|| black_box(mapper.bin(black_box(&cloud))))
    });
    for (w, h) in [(320usize, 240usize), (640, 480)] {
        let cloud = frame_cloud(w, h);
        let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
        group.throughput(Throughput::Elements(cloud.len() as u64));
        group.bench_with_input(
            BenchmarkId::new("bin_points", format!("{w}x{h}")),
            &cloud,
            |b, cl| b.iter(|| black_box(mapper.bin(black_box(cl)))),
        );
    }
    for cell_m in [0.125f32, 0.25] {
        let params = TerrainParams {
            cell_m,
            ..TerrainParams::default()
        };
        let mut mapper = TerrainMapper::new(params).unwrap();
        mapper.bin(&frame_cloud(320, 240));
        group.throughput(Throughput::Elements(mapper.geometry().len() as u64));
        group.bench_function(
            BenchmarkId::new("goodness_cells", format!("{cell_m}m")),
            |b| b.iter(|| black_box(mapper.evaluate().class_counts())),
        );
    }
    let cloud = frame_cloud(320, 240);
    let mut mapper = TerrainMapper::new(TerrainParams::default()).unwrap();
    group.throughput(Throughput::Elements(cloud.len() as u64));
    group.bench_function("map_frame/320x240", |b| {
        b.iter(|| black_box(mapper.map(black_box(&cloud)).class_counts()))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
