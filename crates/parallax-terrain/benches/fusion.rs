//! Criterion benchmarks of fusion over frames: one 640x480 frame folded into the map
//! (transform + binning + Kalman update, points/s), the evaluation of the fused grid,
//! and a whole frame (integrate + evaluate).
//!
//! `cargo bench -p parallax-terrain --bench fusion`

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use parallax_geometry::{GroundFromCamera, RigidTransform};
use parallax_terrain::{
    FusedTerrainMap, FusionParams, HeightVariance, StereoErrorModel, StereoHeightNoise,
    TerrainParams,
};

#[path = "../tests/common/mod.rs"]
mod common;
use common::{frame_cloud, uniform, CAMERA_HEIGHT_M, FOV_DEG, TILT_DEG};

/// The Hyperion rig at 640 columns: f = 320 / tan(31.3°) ≈ 526 px, b = 0.2 m, and a
/// sub-pixel noise of 0.25 px.
fn noise(width: usize) -> StereoHeightNoise {
    let model = StereoErrorModel {
        focal_px: width as f64 / (2.0 * (f64::from(FOV_DEG).to_radians() / 2.0).tan()),
        baseline_m: 0.2,
        disparity_sigma_px: 0.25,
    };
    let pose = GroundFromCamera::from_height_tilt(f64::from(CAMERA_HEIGHT_M), f64::from(TILT_DEG))
        .expect("Hyperion pose");
    StereoHeightNoise::new(&model, &pose).expect("Hyperion model")
}

fn new_map(window_m: Option<f32>) -> FusedTerrainMap {
    let fusion = FusionParams {
        window_m,
        ..FusionParams::default()
    };
    FusedTerrainMap::new(TerrainParams::default(), fusion).expect("default map")
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("fusion");
    let cloud = frame_cloud(640, 480);
    let valid = cloud.iter().filter(|p| p[2].is_finite()).count() as u64;
    let noise = noise(640);
    let mut variances = Vec::new();
    noise.height_variances_m2(&cloud, &mut variances);
    // The second frame of a drive: 0.5 m forward, turned 2° (as the map sees it).
    let step = RigidTransform::planar([0.0, 0.5, 0.0], 2.0);
    let mut map = new_map(None);
    let stats = map
        .integrate(&cloud, HeightVariance::Stereo(&noise), &step)
        .expect("integrate");
    eprintln!(
        "640x480: {} pixels, {valid} valid ground points, {} in the map",
        cloud.len(),
        stats.points_binned
    );
    group.throughput(Throughput::Elements(valid));
    group.bench_function("integrate/640x480_stereo_noise", |b| {
        b.iter(|| {
            black_box(map.integrate(black_box(&cloud), HeightVariance::Stereo(&noise), &step))
        })
    });
    group.bench_function("integrate/640x480_per_point_variance", |b| {
        let v = HeightVariance::PerPoint(&variances);
        b.iter(|| black_box(map.integrate(black_box(&cloud), v, &step)))
    });
    let mut windowed = new_map(Some(6.0));
    group.bench_function("integrate/640x480_window_6m", |b| {
        b.iter(|| {
            black_box(windowed.integrate(black_box(&cloud), HeightVariance::Stereo(&noise), &step))
        })
    });
    group.bench_function("frame/640x480_integrate_evaluate", |b| {
        b.iter(|| {
            let s = map.integrate(black_box(&cloud), HeightVariance::Stereo(&noise), &step);
            black_box((s, map.evaluate().class_counts()))
        })
    });
    group.throughput(Throughput::Elements(map.geometry().len() as u64));
    group.bench_function("evaluate/0.125m", |b| {
        b.iter(|| black_box(map.evaluate().class_counts()))
    });
    // Every point inside the map, random order (the cache-unfriendly case).
    let mut rand = uniform(1);
    let scattered: Vec<[f32; 3]> = (0..1_000_000)
        .map(|_| [rand() * 8.0 - 4.0, rand() * 10.0, 0.1 * rand()])
        .collect();
    let mut map = new_map(None);
    group.throughput(Throughput::Elements(scattered.len() as u64));
    group.bench_function("integrate/uniform_1M_in_map", |b| {
        let id = RigidTransform::IDENTITY;
        b.iter(|| {
            black_box(map.integrate(black_box(&scattered), HeightVariance::Constant(1e-4), &id))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
