//! Matches one rectified pair and writes the left disparity as PFM.
//!
//! match_pair LEFT RIGHT OUT.pfm [--key value ...] [--runs N]
//! Keys are MatcherParams field names (window, min_disparity, disparity_range,
//! threads, prefilter, prefilter_size, prefilter_cap, texture_threshold,
//! uniqueness_ratio, speckle_size, speckle_range, lr_max_diff, lr_check, subpixel, refine_edges, simd;
//! `--algorithm sgm` with p1, p2, p2_gamma, mode (paths8|paths5), census (WxH), band_overlap,
//! gradient_weight, median, reject_cut_range, edge_cleanup_radius, edge_cleanup_step,
//! and OpenCV's names disp12_max_diff, speckle_window_size).
//! With --runs N it prints the median time of N `compute` calls as JSON.

use std::time::Instant;

use parallax_image::{load_gray, write_pfm};
use parallax_matcher::{
    Algorithm, DisparityMatcher, LrCheck, Matcher, MatcherParams, Prefilter, SgmPaths, Simd,
    Subpixel,
};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn parse<T: std::str::FromStr>(key: &str, v: &str) -> Res<T> {
    v.parse::<T>()
        .map_err(|_| format!("--{key}: cannot parse {v:?}").into())
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err("usage: match_pair LEFT RIGHT OUT.pfm [--key value ...] [--runs N]".into());
    }
    let left = load_gray(&args[0])?;
    let right = load_gray(&args[1])?;
    // --algorithm first: it decides the defaults the other keys change
    let sgm = args
        .windows(2)
        .any(|kv| kv[0].trim_start_matches("--") == "algorithm" && kv[1] == "sgm");
    let mut p = if sgm {
        MatcherParams::sgm()
    } else {
        MatcherParams::default()
    };
    let mut runs = 0usize;
    let mut simd = Simd::detect();
    for kv in args[3..].chunks(2) {
        let key = kv[0].trim_start_matches("--").replace('-', "_");
        let v = kv.get(1).ok_or_else(|| format!("--{key} needs a value"))?;
        match key.as_str() {
            "window" | "correlation_window_size" => p.correlation_window_size = parse(&key, v)?,
            "min_disparity" => p.min_disparity = parse(&key, v)?,
            "disparity_range" | "num_disparities" => p.disparity_range = parse(&key, v)?,
            "threads" => p.threads = parse(&key, v)?,
            "prefilter" => {
                p.prefilter = match v.as_str() {
                    "log" => Prefilter::Log,
                    "normalized" => Prefilter::Normalized,
                    "xsobel" => Prefilter::Xsobel,
                    _ => return Err(format!("--prefilter: unknown {v:?}").into()),
                }
            }
            "prefilter_size" => p.prefilter_size = parse(&key, v)?,
            "prefilter_cap" => p.prefilter_cap = parse(&key, v)?,
            "texture_threshold" => p.texture_threshold = parse(&key, v)?,
            "uniqueness_ratio" => p.uniqueness_ratio = parse(&key, v)?,
            "speckle_size" => p.speckle_size = parse(&key, v)?,
            "speckle_range" => p.speckle_range_px = parse(&key, v)?,
            "lr_max_diff" => p.lr_max_diff = parse(&key, v)?,
            "lr_check" => {
                p.lr_check = match v.as_str() {
                    "claims" => LrCheck::Claims,
                    "full" => LrCheck::Full,
                    _ => return Err(format!("--lr_check: unknown {v:?}").into()),
                }
            }
            "subpixel" => {
                p.subpixel = match v.as_str() {
                    "parabola" => Subpixel::Parabola,
                    "equiangular" => Subpixel::Equiangular,
                    _ => return Err(format!("--subpixel: unknown {v:?}").into()),
                }
            }
            "refine_edges" => p.refine_edges = parse(&key, v)?,
            "algorithm" => {
                p.algorithm = match v.as_str() {
                    "bm" => Algorithm::Bm,
                    "sgm" => Algorithm::Sgm,
                    _ => return Err(format!("--algorithm: unknown {v:?}").into()),
                }
            }
            "p1" => p.sgm.p1 = parse(&key, v)?,
            "p2" => p.sgm.p2 = parse(&key, v)?,
            "p2_gamma" => p.sgm.p2_gamma = parse(&key, v)?,
            "mode" => {
                p.sgm.paths = match v.as_str() {
                    "paths8" | "hh" => SgmPaths::Paths8,
                    "paths5" | "sgbm" => SgmPaths::Paths5,
                    _ => return Err(format!("--mode: unknown {v:?}").into()),
                }
            }
            "census" => {
                let (w, h) = v.split_once('x').ok_or("--census: WxH")?;
                p.sgm.census_width = parse(&key, w)?;
                p.sgm.census_height = parse(&key, h)?;
            }
            "gradient_weight" => p.sgm.gradient_weight = parse(&key, v)?,
            "median" => p.sgm.median_filter = parse(&key, v)?,
            "reject_cut_range" => p.sgm.reject_cut_range = parse(&key, v)?,
            "edge_cleanup_radius" => p.sgm.edge_cleanup_radius = parse(&key, v)?,
            "edge_cleanup_step" => p.sgm.edge_cleanup_step = parse(&key, v)?,
            "band_overlap" => p.sgm.band_overlap_rows = parse(&key, v)?,
            "disp12_max_diff" => p.lr_max_diff = parse(&key, v)?,
            "speckle_window_size" => p.speckle_size = parse(&key, v)?,
            "simd" => {
                simd = match v.as_str() {
                    "scalar" => Simd::Scalar,
                    "portable" => Simd::Portable,
                    "sse41" => Simd::Sse41,
                    "avx2" => Simd::Avx2,
                    "avx512" => Simd::Avx512,
                    _ => return Err(format!("--simd: unknown {v:?}").into()),
                }
            }
            "runs" => runs = parse(&key, v)?,
            _ => return Err(format!("unknown option --{key}").into()),
        }
    }
    let mut m = Matcher::with_simd(p.clone(), simd)?;
    let d = m.compute(&left, &right)?;
    write_pfm(&args[2], &d)?;
    if runs > 0 {
        let mut out = d.clone();
        let mut t_ms = Vec::with_capacity(runs);
        for _ in 0..runs {
            let t = Instant::now();
            m.compute_into(&left, &right, &mut out)?;
            t_ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
        t_ms.sort_by(f64::total_cmp);
        let med = t_ms[runs / 2];
        let pd = (left.width() * left.height() * p.disparity_range) as f64 / (med * 1e-3);
        println!(
            "{{\"median_ms\": {med:.3}, \"min_ms\": {:.3}, \"gpd_per_s\": {:.3}, \"simd\": \"{:?}\", \"threads\": {}, \"memory_bytes\": {}}}",
            t_ms[0],
            pd / 1e9,
            m.simd(),
            m.threads(),
            m.memory_bytes()
        );
    }
    Ok(())
}
