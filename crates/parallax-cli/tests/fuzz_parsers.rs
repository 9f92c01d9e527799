//! Fuzzing that stays (#20): every parser of a file a user or a peer hands Parallax is fed
//! mutations of real inputs (bit flips, overwritten runs, truncations, duplicated chunks,
//! and the numbers that broke readers before: huge sizes, NaN, 1e308, −1) and must return
//! an error or a value — never panic, never take long. Each target runs for
//! `PARALLAX_FUZZ_SECONDS` (default 1 s, the bounded run of CI); the longer run:
//!
//! ```sh
//! PARALLAX_FUZZ_SECONDS=300 cargo test --release -p parallax-cli --test fuzz_parsers -- --test-threads 1
//! ```
//!
//! The mutator is seeded (`PARALLAX_FUZZ_SEED`, default a fixed value, so CI is
//! reproducible); a failing input is kept under `target/fuzz-failures/` and named in the
//! failure. Seeds are the project's own good and bad files (`parallax-stereo/calib`,
//! `parallax-stereo/tests/bad`) and files the test writes with Parallax's own writers.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;
use common::Scratch;

/// One call of a parser on one input may take at most this long.
const SLOW_INPUT: Duration = Duration::from_secs(3);

/// xorshift64*: a small, seeded generator for the mutations (not for anything secret).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Tokens that broke readers before, spliced into text and binary inputs alike.
const NASTY: &[&[u8]] = &[
    b"65536",
    b"4294967295",
    b"18446744073709551615",
    b"-1",
    b"0",
    b"nan",
    b"NaN",
    b"inf",
    b"1e308",
    b"-1e308",
    b"1e10",
    b"\xff\xff\xff\xff",
    b"\x00\x00\x00\x00",
    b"\n",
    b" ",
    b"[",
    b"]",
    b"{",
    b"\"",
];

fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = v.len();
        match rng.below(6) {
            0 if len > 0 => {
                let i = rng.below(len);
                v[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                let n = 1 + rng.below(16.min(len - i));
                for b in &mut v[i..i + n] {
                    *b = rng.next() as u8;
                }
            }
            2 => v.truncate(rng.below(len + 1)),
            3 if len > 0 => {
                let i = rng.below(len);
                let n = 1 + rng.below(64.min(len - i));
                let chunk = v[i..i + n].to_vec();
                let at = rng.below(len + 1);
                v.splice(at..at, chunk);
            }
            _ => {
                let token = NASTY[rng.below(NASTY.len())];
                let at = rng.below(len + 1);
                // replace a number-like run at `at` with the token
                let end = (at..len)
                    .find(|&j| !(v[j].is_ascii_digit() || b".-+eE".contains(&v[j])))
                    .unwrap_or(len)
                    .max(at);
                v.splice(at..end, token.iter().copied());
            }
        }
    }
    v
}

fn seed_from_env() -> u64 {
    std::env::var("PARALLAX_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_1234_abcd_0001)
        | 1
}

fn budget() -> Duration {
    let s = std::env::var("PARALLAX_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s > 0.0)
        .unwrap_or(1.0);
    Duration::from_secs_f64(s)
}

/// Where a failing input is kept.
fn failure_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fuzz-failures")
}

/// Feeds mutations of `seeds` to `parse` (given the input's bytes, written to a file
/// named `input.<ext>` in a scratch folder) for the time budget; returns the inputs run.
fn fuzz(name: &str, ext: &str, seeds: &[Vec<u8>], parse: &dyn Fn(&Path, &[u8])) -> usize {
    assert!(!seeds.is_empty(), "{name}: no seeds");
    let scratch = Scratch::new(&format!("fuzz-{name}"));
    let file = scratch.join(&format!("input.{ext}"));
    let mut rng = Rng(seed_from_env()
        ^ name
            .bytes()
            .fold(0u64, |h, b| h.rotate_left(5) ^ u64::from(b)));
    let (start, budget) = (Instant::now(), budget());
    let mut runs = 0usize;
    // the seeds themselves first, then mutations
    while runs < seeds.len() || start.elapsed() < budget {
        let input = if runs < seeds.len() {
            seeds[runs].clone()
        } else {
            mutate(&seeds[rng.below(seeds.len())], &mut rng)
        };
        std::fs::write(&file, &input).expect("write the fuzz input");
        let t = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| parse(&file, &input)));
        let took = t.elapsed();
        if outcome.is_err() || took > SLOW_INPUT {
            let dir = failure_dir();
            let _ = std::fs::create_dir_all(&dir);
            let kept = dir.join(format!("{name}-{runs}.{ext}"));
            let _ = std::fs::write(&kept, &input);
            panic!(
                "{name}: input {runs} {} (kept as {}; PARALLAX_FUZZ_SEED={})",
                if outcome.is_err() {
                    "panicked".to_string()
                } else {
                    format!("took {took:?}")
                },
                kept.display(),
                seed_from_env()
            );
        }
        runs += 1;
    }
    eprintln!(
        "{name}: {runs} inputs in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    runs
}

fn files_in(dir: &Path, ext: &[&str]) -> Vec<Vec<u8>> {
    let mut out: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| ext.contains(&e))
        })
        .filter_map(|p| std::fs::read(&p).ok().map(|b| (p, b)))
        .collect();
    out.sort();
    out.into_iter().map(|(_, b)| b).collect()
}

fn stereo_dir(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../parallax-stereo")
        .join(sub)
}

/// A small float map with invalid pixels (a disparity).
fn small_disparity() -> parallax_image::Image<f32> {
    let mut d = parallax_image::Image::new(13, 7, 0.0f32);
    for y in 0..7 {
        for x in 0..13 {
            d.set(
                x,
                y,
                if (x + y) % 5 == 0 {
                    f32::INFINITY
                } else {
                    x as f32 * 1.5
                },
            );
        }
    }
    d
}

#[test]
fn pfm_and_png_readers_survive_mutations() {
    let s = Scratch::new("fuzz-seeds-img");
    let pfm = s.join("d.pfm");
    parallax_image::write_pfm(&pfm, &small_disparity()).unwrap();
    let mut seeds = vec![std::fs::read(&pfm).unwrap()];
    seeds.extend(files_in(&stereo_dir("tests/bad"), &["pfm"]));
    fuzz("pfm", "pfm", &seeds, &|path, _| {
        let _ = parallax_image::read_pfm(path);
    });
    let png8 = s.join("g.png");
    let g = parallax_image::Image::new(9, 5, 77u8);
    parallax_image::save_gray_png(&png8, &g).unwrap();
    let png16 = s.join("d16.png");
    parallax_image::write_disparity_png16(&png16, &small_disparity()).unwrap();
    let mut seeds = vec![
        std::fs::read(&png8).unwrap(),
        std::fs::read(&png16).unwrap(),
    ];
    seeds.extend(files_in(&stereo_dir("tests/bad"), &["png"]));
    fuzz("png", "png", &seeds, &|path, bytes| {
        let _ = parallax_image::load_gray(path);
        let _ = parallax_image::load_gray_u16(path);
        let _ = parallax_image::read_disparity_png16(path);
        let _ = parallax_image::decode_gray(path, bytes);
    });
}

#[test]
fn ply_reader_survives_mutations() {
    let s = Scratch::new("fuzz-seeds-ply");
    let cloud = parallax_stereo::PointCloud {
        width: 2,
        height: 2,
        points: vec![
            [1.0, 2.0, 3.0],
            [f32::NAN; 3],
            [4.0, 5.0, 6.0],
            [0.5, 0.25, 9.0],
        ],
        intensity: Some(vec![1, 2, 3, 4]),
        frame: parallax_stereo::cloud::CloudFrame::Ground,
    };
    let mut seeds = Vec::new();
    for (i, format) in [
        parallax_stereo::PlyFormat::Ascii,
        parallax_stereo::PlyFormat::BinaryLittleEndian,
    ]
    .into_iter()
    .enumerate()
    {
        let p = s.join(&format!("c{i}.ply"));
        parallax_stereo::write_ply_organized(&p, &cloud, format).unwrap();
        seeds.push(std::fs::read(&p).unwrap());
    }
    seeds.extend(files_in(&stereo_dir("tests/bad"), &["ply"]));
    fuzz("ply", "ply", &seeds, &|path, _| {
        let _ = parallax_stereo::read_ply(path);
    });
}

#[test]
fn calibration_readers_survive_mutations() {
    let mut seeds = files_in(&stereo_dir("calib"), &["yml", "yaml", "txt", "toml"]);
    seeds.extend(files_in(
        &stereo_dir("tests/bad"),
        &["yml", "yaml", "txt", "toml"],
    ));
    let rig = parallax_stereo::StereoCalibration::from_geometry(
        &parallax_stereo::RectifiedGeometry {
            width: 640,
            height: 480,
            f_px: 500.0,
            fy_px: 500.0,
            cx_px: 319.5,
            cy_px: 239.5,
            doffs_px: 0.0,
            baseline_m: 0.2,
        },
        "fuzz",
    );
    seeds.push(
        parallax_stereo::calib::calibration_to_toml(&rig)
            .unwrap()
            .into_bytes(),
    );
    seeds.push(
        parallax_stereo::calib::geometry_to_middlebury(&rig.geometry().unwrap()).into_bytes(),
    );
    seeds.push(b"P0: 700 0 600 0 0 700 180 0 0 0 1 0\nP1: 700 0 600 -380 0 700 180 0 0 0 1 0\nP2: 700 0 600 45 0 700 180 0 0 0 1 0\nP3: 700 0 600 -340 0 700 180 0 0 0 1 0\n".to_vec());
    fuzz("calibration", "txt", &seeds, &|path, _| {
        if let Ok(c) = parallax_stereo::load_calibration(&[path.to_path_buf()]) {
            // a calibration that loads must also rectify or refuse, never hang or panic
            let _ = parallax_stereo::Rectifier::new(&c.with_image_size(64, 48), 0.0);
        }
        let _ = parallax_stereo::load_calibration_with_cameras(&[path.to_path_buf()], Some((2, 3)));
    });
    // a ROS camera_info pair: mutate the right file against a good left one
    let left = stereo_dir("tests/bad/ros_left_ok.yaml");
    let ros_seeds = vec![std::fs::read(&left).unwrap()];
    fuzz("camera_info_pair", "yaml", &ros_seeds, &|path, _| {
        let _ = parallax_stereo::load_calibration(&[left.clone(), path.to_path_buf()]);
    });
}

#[test]
fn robot_catalog_poses_and_bench_readers_survive_mutations() {
    let design = Path::new(env!("CARGO_MANIFEST_DIR")).join("../parallax-design");
    let mut seeds = files_in(&design.join("catalog"), &["toml"]);
    seeds.extend(files_in(&design.join("presets"), &["toml"]));
    seeds.push(
        b"[robot]\nvelocity_m_s = 0.3\n[camera]\ncolumns = 320\nrows = 240\n[compute]\ncpus = 2\n"
            .to_vec(),
    );
    fuzz("design_toml", "toml", &seeds, &|path, bytes| {
        let text = String::from_utf8_lossy(bytes);
        if let Ok(loader) = parallax_design::RobotLoader::from_toml_str(&text, "fuzz") {
            if let Ok(robot) = loader.build() {
                let _ = parallax_design::evaluate(&robot);
            }
        }
        let _ = parallax_design::sweep::Catalog::from_file(path);
    });
    let poses = b"# t x y z qx qy qz qw\n0 0 0 0 0 0 0 1\n0.1 0.5 0 0 0 0 0 1\n0.2 1.0 0.1 0 0 0 0.0998 0.995\n".to_vec();
    fuzz("tum_poses", "txt", &[poses], &|_, bytes| {
        let _ = parallax_geometry::parse_tum_poses(&String::from_utf8_lossy(bytes), "fuzz");
        let _ = parallax_geometry::parse_tum_poses_for_frames(
            &String::from_utf8_lossy(bytes),
            "fuzz",
            3,
        );
    });
    let mut seeds = files_in(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../parallax-bench/tests/fixtures"),
        &["json"],
    );
    seeds.extend(files_in(&design.join("catalog"), &["json"]));
    seeds.push(br#"{"machine":{"cpu":"x"},"results":[{"columns":320,"rows":240,"stage":"stereo","median_ms":10.0}]}"#.to_vec());
    fuzz("bench_json", "json", &seeds, &|path, _| {
        let _ = parallax_bench::BenchReport::load(path);
    });
}

#[test]
fn wire_messages_and_ros_messages_survive_mutations() {
    let seeds = vec![
        parallax_transport::wire::encode_probe(7, 2, b"payload", false),
        parallax_transport::wire::encode_refusal(3, 1, "busy"),
    ];
    fuzz("wire", "bin", &seeds, &|_, bytes| {
        let _ = parallax_transport::wire::decode(bytes);
    });
    use parallax_ros::msg::{CameraInfo, CompressedImage, Image};
    let img = Image {
        height: 4,
        width: 6,
        encoding: "bgr8".into(),
        step: 18,
        data: vec![7; 72],
        ..Default::default()
    };
    let seeds = vec![
        parallax_ros::cdr::encode(&img).unwrap(),
        parallax_ros::cdr::encode(&CameraInfo::default()).unwrap(),
        parallax_ros::cdr::encode(&CompressedImage {
            format: "png".into(),
            data: std::fs::read(stereo_dir("tests/bad/left_64x48.png")).unwrap(),
            ..Default::default()
        })
        .unwrap(),
    ];
    fuzz("ros_cdr", "cdr", &seeds, &|_, bytes| {
        if let Ok(m) = parallax_ros::cdr::decode::<Image>(bytes, "fuzz") {
            let _ = parallax_ros::convert::image_to_gray(&m, "fuzz");
        }
        if let Ok(m) = parallax_ros::cdr::decode::<CompressedImage>(bytes, "fuzz") {
            let _ = parallax_ros::convert::compressed_to_gray(&m, "fuzz");
        }
        let _ = parallax_ros::cdr::decode::<CameraInfo>(bytes, "fuzz");
    });
}

#[test]
fn bag_reader_survives_mutations_of_its_mcap_file() {
    use parallax_ros::bag::{BagReader, BagWriter};
    use parallax_ros::msg::Image;
    let s = Scratch::new("fuzz-seeds-bag");
    let bag = s.join("bag");
    let mut w = BagWriter::create(&bag).unwrap();
    let topic = w.add_topic::<Image>("/stereo/left/image_raw").unwrap();
    for k in 0..3u64 {
        let img = Image {
            height: 4,
            width: 4,
            encoding: "mono8".into(),
            step: 4,
            data: vec![k as u8; 16],
            ..Default::default()
        };
        w.write(topic, k * 1000, &img).unwrap();
    }
    let bag = w.finish().unwrap();
    let mcap = std::fs::read_dir(&bag)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .expect("the bag's MCAP file");
    let seeds = vec![std::fs::read(&mcap).unwrap()];
    fuzz("mcap", "mcap", &seeds, &|path, _| {
        if let Ok(reader) = BagReader::open(path) {
            let _ = reader.topic_list();
            for m in reader.messages().take(100) {
                match m {
                    Ok(m) => {
                        if let Ok(img) = parallax_ros::cdr::decode::<Image>(&m.data, "fuzz") {
                            let _ = parallax_ros::convert::image_to_gray(&img, "fuzz");
                        }
                    }
                    Err(_) => break,
                }
            }
        }
    });
}

#[test]
fn the_mutator_changes_inputs_and_is_reproducible() {
    let seed = b"P0: 1 2 3\nwidth=640\n".to_vec();
    let (mut a, mut b) = (Rng(42), Rng(42));
    let (x, y) = (mutate(&seed, &mut a), mutate(&seed, &mut b));
    assert_eq!(x, y, "same seed, same mutation");
    let changed = (0..50).filter(|_| mutate(&seed, &mut a) != seed).count();
    assert!(changed > 40, "{changed} of 50 mutations changed the input");
}
