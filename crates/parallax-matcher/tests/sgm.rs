//! Semi-global matching: every kernel gives the same bits, the optimised passes equal a
//! textbook implementation of the definition, and bands (threads, hosts, memory strips)
//! stay close to the one-band map.

use parallax_image::{GrayImage, Image};
use parallax_matcher::codes::INVALID_CODE;
use parallax_matcher::{
    DisparityMatcher, Matcher, MatcherParams, SemiGlobalMatcher, SgmPaths, Simd,
};

/// A textured pair whose disparity steps from `near` (left half) to `far` (right half).
fn pair(w: usize, h: usize, near: usize, far: usize, seed: u64) -> (GrayImage, GrayImage) {
    let tex = |x: i64, y: i64| {
        let v = (x.wrapping_mul(7919) ^ y.wrapping_mul(104_729) ^ (seed as i64))
            .wrapping_mul(2_654_435_761);
        ((v >> 13) & 0xFF) as u8
    };
    let d = |x: usize| if x < w / 2 { near } else { far };
    let left = Image::from_fn(w, h, |x, y| tex(x as i64, y as i64));
    // right(xr) = left(xr + d): the right image sees each left pixel d to the left
    let right = Image::from_fn(w, h, |x, y| {
        let dd = d((x + near).min(w - 1));
        tex((x + dd) as i64, y as i64)
    });
    (left, right)
}

fn params(range: usize, min_d: i32, paths: SgmPaths) -> MatcherParams {
    let mut p = MatcherParams::sgm();
    p.disparity_range = range;
    p.min_disparity = min_d;
    p.sgm.paths = paths;
    p
}

fn supported() -> Vec<Simd> {
    [Simd::Scalar, Simd::Portable, Simd::Avx2, Simd::Avx512]
        .into_iter()
        .filter(|s| s.is_supported())
        .collect()
}

#[test]
fn every_kernel_gives_the_scalar_bits() {
    let cases = [
        (37, 19, 7, 0),
        (96, 40, 16, 0),
        (130, 33, 33, -3),
        (80, 20, 64, 0),
        (200, 30, 80, 5),
        // 128 and 160 lanes: the decision's window in registers, and in memory
        (230, 12, 100, -4),
        (260, 10, 150, 3),
    ];
    for (k, &(w, h, range, min_d)) in cases.iter().enumerate() {
        let (l, r) = pair(w, h, 9, 3, k as u64);
        for paths in [SgmPaths::Paths8, SgmPaths::Paths5] {
            let p = params(range, min_d, paths);
            let truth = SemiGlobalMatcher::with_simd(p.clone(), Simd::Scalar)
                .unwrap()
                .compute_fixed(&l, &r)
                .unwrap();
            for simd in supported() {
                let got = SemiGlobalMatcher::with_simd(p.clone(), simd)
                    .unwrap()
                    .compute_fixed(&l, &r)
                    .unwrap();
                assert_eq!(got.data(), truth.data(), "{simd:?} {paths:?} case {k}");
            }
        }
    }
}

#[test]
fn every_kernel_gives_the_scalar_bits_with_other_census_windows_and_gradient_weights() {
    // the AVX-512 census fills one to eight byte planes; the cost's gradient table covers
    // every weight and cap; the decision sees other uniqueness ratios; constant and
    // adapted P2, edge cleanup on and off
    let cases = [
        (70, 14, 24, 0, (5, 5), 0, 31, 10),
        (131, 12, 40, -6, (7, 7), 8, 63, 0),
        (65, 11, 64, 2, (3, 3), 16, 20, 50),
        (90, 13, 48, 0, (9, 7), 4, 31, 99),
    ];
    for (k, &(w, h, range, min_d, (cw, ch), gw, cap, uniq)) in cases.iter().enumerate() {
        let (l, r) = pair(w, h, 7, 2, 100 + k as u64);
        for paths in [SgmPaths::Paths8, SgmPaths::Paths5] {
            let mut p = params(range, min_d, paths);
            p.sgm.census_width = cw;
            p.sgm.census_height = ch;
            p.sgm.gradient_weight = gw;
            p.prefilter_cap = cap;
            p.uniqueness_ratio = uniq;
            // the constant P2 (no image read in the passes) beside the default adapted one,
            // and the edge cleanup after the decision
            p.sgm.p2_gamma = if k % 2 == 0 { 0 } else { 8 };
            p.sgm.edge_cleanup_radius = if k < 2 { 4 } else { 0 };
            let truth = SemiGlobalMatcher::with_simd(p.clone(), Simd::Scalar)
                .unwrap()
                .compute_fixed(&l, &r)
                .unwrap();
            for simd in supported() {
                let got = SemiGlobalMatcher::with_simd(p.clone(), simd)
                    .unwrap()
                    .compute_fixed(&l, &r)
                    .unwrap();
                assert_eq!(got.data(), truth.data(), "{simd:?} {paths:?} case {k}");
            }
        }
    }
}

#[test]
fn a_shifted_texture_is_matched_densely_at_its_disparity() {
    let (l, r) = pair(160, 60, 6, 6, 3);
    let d = Matcher::new(params(32, 0, SgmPaths::Paths8))
        .unwrap()
        .compute(&l, &r)
        .unwrap();
    let valid: Vec<f32> = d.data().iter().copied().filter(|v| v.is_finite()).collect();
    assert!(
        valid.len() as f64 > 0.9 * d.data().len() as f64 * (1.0 - 32.0 / 160.0),
        "{} valid",
        valid.len()
    );
    let right = valid.iter().filter(|&&v| (v - 6.0).abs() <= 0.25).count();
    assert!(
        right as f64 > 0.98 * valid.len() as f64,
        "{right} of {}",
        valid.len()
    );
}

#[test]
fn a_flat_image_is_invalid_not_zero() {
    let flat: GrayImage = Image::new(64, 32, 128u8);
    let mut m = SemiGlobalMatcher::new(params(16, 0, SgmPaths::Paths8)).unwrap();
    let d = m.compute_fixed(&flat, &flat).unwrap();
    assert!(
        d.data().iter().all(|&c| c == INVALID_CODE),
        "ties are rejected by uniqueness"
    );
}

#[test]
fn bands_of_a_split_merge_to_the_same_split_on_threads() {
    // host-style: each band alone with its overlap, then the seams' speckle pass,
    // equals the matcher running the same bands on threads
    let (l, r) = pair(120, 97, 8, 4, 11);
    let mut p = params(24, 0, SgmPaths::Paths8);
    p.sgm.band_overlap_rows = 16;
    let n = 3;
    let mut threaded = p.clone();
    threaded.threads = n;
    let want = SemiGlobalMatcher::new(threaded)
        .unwrap()
        .compute(&l, &r)
        .unwrap();
    let mut m = SemiGlobalMatcher::new(p.clone()).unwrap();
    let bands = parallax_matcher::split_rows(l.height(), n);
    let mut merged = Image::new(l.width(), l.height(), f32::INFINITY);
    for b in &bands {
        let part = m.compute_rows_speckled(&l, &r, b.clone()).unwrap();
        merged.data_mut()[b.start * l.width()..b.end * l.width()].copy_from_slice(part.data());
    }
    let starts: Vec<usize> = bands.iter().map(|b| b.start).collect();
    let mut scratch = parallax_matcher::SpeckleScratch::default();
    parallax_matcher::filter_speckles_seams(
        &mut merged,
        p.speckle_size,
        p.speckle_range_px,
        &starts,
        &mut scratch,
    );
    let same = want
        .data()
        .iter()
        .zip(merged.data())
        .all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same);
}

#[test]
fn five_path_bands_with_the_whole_frame_as_context_are_one_band() {
    // five paths read context above a band only; with all of it the vertical paths arrive
    // as in one band, so the balanced cut must give the one-band map bit for bit
    let (l, r) = pair(150, 97, 9, 3, 7);
    let mut p = params(32, 0, SgmPaths::Paths5);
    p.sgm.band_overlap_rows = 200;
    let one = SemiGlobalMatcher::new(p.clone())
        .unwrap()
        .compute(&l, &r)
        .unwrap();
    for threads in [2, 3, 4] {
        let mut q = p.clone();
        q.threads = threads;
        let d = SemiGlobalMatcher::new(q).unwrap().compute(&l, &r).unwrap();
        let same = one
            .data()
            .iter()
            .zip(d.data())
            .all(|(a, b)| a.to_bits() == b.to_bits());
        let diff: Vec<(usize, usize, f32, f32)> = one
            .data()
            .iter()
            .zip(d.data())
            .enumerate()
            .filter(|(_, (a, b))| a.to_bits() != b.to_bits())
            .map(|(i, (a, b))| (i % l.width(), i / l.width(), *a, *b))
            .take(12)
            .collect();
        assert!(same, "{threads} threads: {diff:?}");
    }
}

#[test]
fn bands_differ_from_one_band_in_few_pixels() {
    let (l, r) = pair(200, 150, 10, 4, 5);
    for paths in [SgmPaths::Paths8, SgmPaths::Paths5] {
        bands_differ_in_few_pixels(&l, &r, paths);
    }
}

fn bands_differ_in_few_pixels(l: &GrayImage, r: &GrayImage, paths: SgmPaths) {
    let p = params(32, 0, paths);
    let one = SemiGlobalMatcher::new(p.clone())
        .unwrap()
        .compute(l, r)
        .unwrap();
    for (threads, max_volume_bytes) in [(4, 0), (1, 200 * 64 * 2 * 60)] {
        let mut q = p.clone();
        q.threads = threads;
        q.sgm.max_volume_bytes = max_volume_bytes;
        let mut m = SemiGlobalMatcher::new(q).unwrap();
        let d = m.compute(l, r).unwrap();
        let differ = one
            .data()
            .iter()
            .zip(d.data())
            .filter(|(a, b)| {
                a.is_finite() != b.is_finite() || (a.is_finite() && (*a - *b).abs() > 1.0)
            })
            .count();
        assert!(
            (differ as f64) < 0.005 * one.data().len() as f64,
            "{paths:?}, {threads} threads: {differ} pixels differ"
        );
    }
}

#[test]
fn a_memory_bound_shrinks_the_buffers() {
    let (l, r) = pair(200, 400, 10, 4, 5);
    let p = params(32, 0, SgmPaths::Paths8);
    let mut whole = SemiGlobalMatcher::new(p.clone()).unwrap();
    whole.compute(&l, &r).unwrap();
    let mut q = p;
    // 200 context rows of 200 x 64 lanes x 3 bytes (twice what 32 disparities need: half
    // the rows fit)
    q.sgm.max_volume_bytes = 200 * 200 * 64 * 3;
    let mut strips = SemiGlobalMatcher::new(q).unwrap();
    let d = strips.compute(&l, &r).unwrap();
    assert!(
        (strips.memory_bytes() as f64) < 0.8 * whole.memory_bytes() as f64,
        "{} vs {}",
        strips.memory_bytes(),
        whole.memory_bytes()
    );
    assert!(d.data().iter().filter(|v| v.is_finite()).count() > d.data().len() / 2);
}

#[test]
fn bad_parameters_are_named() {
    let mut p = MatcherParams::sgm();
    p.sgm.p2 = p.sgm.p1;
    let e = Matcher::new(p).err().unwrap().to_string();
    assert!(e.contains("p1/p2"), "{e}");
    let mut p = MatcherParams::sgm();
    p.sgm.census_width = 11;
    let e = Matcher::new(p).err().unwrap().to_string();
    assert!(e.contains("census"), "{e}");
    let mut p = MatcherParams::sgm();
    p.uniqueness_ratio = 100;
    assert!(Matcher::new(p).is_err());
}

/// The definition, written plainly: census 9x7 (edges replicated), Hamming costs (255
/// outside the right image), eight paths with u8 saturating costs, sums, winner with
/// uniqueness, parabola sub-pixel and the left-right check; no median, no speckle filter.
fn textbook(l: &GrayImage, r: &GrayImage, p: &MatcherParams) -> Vec<i16> {
    let (w, h, nd) = (l.width() as i64, l.height() as i64, p.disparity_range);
    let census = |img: &GrayImage, x: i64, y: i64| -> u64 {
        let at = |x: i64, y: i64| img.get(x.clamp(0, w - 1) as usize, y.clamp(0, h - 1) as usize);
        let c = at(x, y);
        let mut bits = 0u64;
        let mut k = 0;
        for dy in -3..=3 {
            for dx in -4..=4 {
                if dx == 0 && dy == 0 {
                    continue;
                }
                bits |= u64::from(at(x + dx, y + dy) < c) << k;
                k += 1;
            }
        }
        bits
    };
    let idx = |x: i64, y: i64, d: usize| ((y * w + x) as usize) * nd + d;
    let mut cost = vec![255u8; (w * h) as usize * nd];
    for y in 0..h {
        for x in 0..w {
            for d in 0..nd {
                let xr = (x - i64::from(p.min_disparity) - d as i64).clamp(0, w - 1);
                cost[idx(x, y, d)] = (census(l, x, y) ^ census(r, xr, y)).count_ones() as u8;
            }
        }
    }
    let (p1, p2) = (p.sgm.p1 as u8, p.sgm.p2 as u8);
    // the intensity-adapted P2: P1 + (P2 - P1) g / (g + |S(p) - S(q)|) on the 3x3 box mean S
    let smooth = |x: i64, y: i64| -> i64 {
        let mut sum = 0;
        for dy in -1..=1 {
            for dx in -1..=1 {
                sum += i64::from(l.get(
                    (x + dx).clamp(0, w - 1) as usize,
                    (y + dy).clamp(0, h - 1) as usize,
                ));
            }
        }
        (sum + 4) / 9
    };
    let p2_between = |x: i64, y: i64, px: i64, py: i64| -> u8 {
        let g = f64::from(p.sgm.p2_gamma);
        if p.sgm.p2_gamma == 0 {
            return p2;
        }
        let step = (smooth(x, y) - smooth(px, py)).abs() as f64;
        let (a, b) = (f64::from(p1), f64::from(p2));
        (a + (b - a) * g / (g + step)).round().max(a + 1.0).min(b) as u8
    };
    let mut sums = vec![0u16; cost.len()];
    for (dx, dy) in [
        (1, 0),
        (-1, 0),
        (0, 1),
        (1, 1),
        (-1, 1),
        (0, -1),
        (1, -1),
        (-1, -1),
    ]
    .into_iter()
    // five paths: the horizontal pair and the three from the row above
    .take(p.sgm.paths.count())
    {
        let mut lr = vec![0u8; cost.len()];
        // visit so that (x - dx, y - dy) comes first
        let ys: Vec<i64> = if dy >= 0 {
            (0..h).collect()
        } else {
            (0..h).rev().collect()
        };
        let xs: Vec<i64> = if dx >= 0 {
            (0..w).collect()
        } else {
            (0..w).rev().collect()
        };
        for &y in &ys {
            for &x in &xs {
                let (px, py) = (x - dx, y - dy);
                let has_prev = (0..w).contains(&px) && (0..h).contains(&py);
                let prev: Vec<u8> = if has_prev {
                    (0..nd).map(|d| lr[idx(px, py, d)]).collect()
                } else {
                    vec![0; nd]
                };
                let pmin = *prev.iter().min().unwrap();
                let p2 = if has_prev {
                    p2_between(x, y, px, py)
                } else {
                    p2
                };
                for d in 0..nd {
                    let below = if d > 0 {
                        prev[d - 1].saturating_add(p1)
                    } else {
                        255
                    };
                    let above = if d + 1 < nd {
                        prev[d + 1].saturating_add(p1)
                    } else {
                        255
                    };
                    let t = prev[d].min(below).min(above).min(pmin.saturating_add(p2));
                    let v = cost[idx(x, y, d)].saturating_add(t - pmin);
                    lr[idx(x, y, d)] = v;
                    sums[idx(x, y, d)] += u16::from(v);
                }
            }
        }
    }
    let mut out = vec![INVALID_CODE; (w * h) as usize];
    for y in 0..h {
        let mut right_best = vec![(u16::MAX, 0usize); w as usize];
        let mut row = vec![INVALID_CODE; w as usize];
        for x in 0..w {
            let valid: Vec<usize> = (0..nd)
                .filter(|&d| (0..w).contains(&(x - i64::from(p.min_disparity) - d as i64)))
                .collect();
            let (Some(&lo), Some(&hi1)) = (valid.first(), valid.last()) else {
                continue;
            };
            let s = |d: usize| sums[idx(x, y, d)];
            let min = (0..nd).map(s).min().unwrap();
            let best = (0..nd).find(|&d| s(d) == min).unwrap();
            for &d in &valid {
                let xr = (x - i64::from(p.min_disparity) - d as i64) as usize;
                if s(d) < right_best[xr].0
                    || (s(d) == right_best[xr].0 && right_best[xr].0 == u16::MAX)
                {
                    right_best[xr] = (s(d), d);
                }
            }
            let unique = (0..nd).all(|d| {
                d.abs_diff(best) <= 1
                    || u32::from(s(d)) * (100 - p.uniqueness_ratio) > u32::from(min) * 100
            });
            let cut = (hi1 + 1 < nd && best >= hi1) || (lo > 0 && best <= lo);
            if !unique || cut {
                continue;
            }
            let mut code = best as i32 * 8;
            if best > 0 && best + 1 < nd {
                let (a, b) = (i32::from(s(best - 1)), i32::from(s(best + 1)));
                let den = (a + b - 2 * i32::from(min)).max(1);
                code += ((a - b) * 8 + den) / (2 * den);
            }
            row[x as usize] = (code + p.min_disparity * 8) as i16;
        }
        for x in 0..w {
            let c = row[x as usize];
            if c == INVALID_CODE {
                continue;
            }
            let fails = |d: i64| {
                let xr = x - d;
                (0..w).contains(&xr)
                    && right_best[xr as usize].0 != u16::MAX
                    && (right_best[xr as usize].1 as i64 + i64::from(p.min_disparity) - d).abs()
                        > i64::from(p.lr_max_diff)
            };
            let c = i64::from(c);
            if fails(c.div_euclid(8)) && fails((c + 7).div_euclid(8)) {
                row[x as usize] = INVALID_CODE;
            }
        }
        out[(y * w) as usize..((y + 1) * w) as usize].copy_from_slice(&row);
    }
    out
}

#[test]
fn the_passes_equal_the_textbook_definition() {
    for (k, &(w, h, range, min_d)) in [(48usize, 20usize, 12usize, 0i32), (41, 17, 9, -2)]
        .iter()
        .enumerate()
    {
        let (l, r) = pair(w, h, 5, 2, 40 + k as u64);
        for paths in [SgmPaths::Paths8, SgmPaths::Paths5] {
            let mut p = params(range, min_d, paths);
            // the second shape with the intensity-adapted P2
            p.sgm.p2_gamma = if k == 1 { 16 } else { 0 };
            p.sgm.median_filter = false;
            // census only: the gradient term is checked kernel against kernel above
            p.sgm.gradient_weight = 0;
            p.speckle_size = 0;
            let want = textbook(&l, &r, &p);
            for simd in supported() {
                let got = SemiGlobalMatcher::with_simd(p.clone(), simd)
                    .unwrap()
                    .compute_fixed(&l, &r)
                    .unwrap();
                let differ = got.data().iter().zip(&want).filter(|(a, b)| a != b).count();
                assert_eq!(
                    differ,
                    0,
                    "{simd:?} {paths:?} case {k}: {differ} of {} codes differ",
                    want.len()
                );
            }
        }
    }
}

#[test]
fn an_image_without_rows_or_columns_is_an_error_on_every_kernel() {
    for simd in supported() {
        for (w, h) in [(64, 0), (0, 8)] {
            let img = Image::new(w, h, 0u8);
            let mut m = SemiGlobalMatcher::with_simd(params(16, 0, SgmPaths::Paths8), simd)
                .expect("valid parameters");
            let e = m.compute(&img, &img);
            assert!(e.is_err(), "{simd:?} {w}x{h}: no error");
        }
    }
}
