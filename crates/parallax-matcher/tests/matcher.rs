//! Behaviour of the block matcher on small synthetic images (fast) and one real pair.

use parallax_image::{load_gray, testdata::shared_data_or_skip, GrayImage, Image};
use parallax_matcher::codes::INVALID_CODE;
use parallax_matcher::{
    filter_speckles, filter_speckles_seams, BlockMatcher, DisparityMatcher, LrCheck, MatchError,
    MatcherParams, Prefilter, Simd, SpeckleScratch,
};
use proptest::prelude::*;

mod common;
use common::{shifted, xorshift_bytes};

/// Deterministic textured image (xorshift noise smoothed a little).
fn noise(w: usize, h: usize, seed: u64) -> GrayImage {
    let raw = xorshift_bytes(w * h, seed);
    Image::from_fn(w, h, |x, y| {
        let a = u16::from(raw[y * w + x]);
        let b = u16::from(raw[y * w + (x + 1) % w]);
        ((a + b) / 2) as u8
    })
}

fn params(window: usize, range: usize) -> MatcherParams {
    MatcherParams {
        correlation_window_size: window,
        disparity_range: range,
        ..MatcherParams::default()
    }
}

#[test]
fn constant_shift_is_recovered_with_every_prefilter() {
    let left = noise(96, 40, 7);
    let right = shifted(&left, 11);
    for prefilter in [Prefilter::Xsobel, Prefilter::Normalized, Prefilter::Log] {
        let p = MatcherParams {
            prefilter,
            ..params(9, 32)
        };
        let d = BlockMatcher::new(p)
            .unwrap()
            .compute(&left, &right)
            .unwrap();
        let inner: Vec<f32> = (10..30)
            .flat_map(|y| (20..80).map(move |x| (x, y)))
            .map(|(x, y)| d.get(x, y))
            .collect();
        let good = inner.iter().filter(|v| (**v - 11.0).abs() <= 0.25).count();
        assert!(
            good * 100 >= inner.len() * 95,
            "{prefilter:?}: {good} of {}",
            inner.len()
        );
    }
}

#[test]
fn textureless_and_saturated_images_give_invalid_pixels() {
    for v in [0u8, 128, 255] {
        let img = GrayImage::new(64, 32, v);
        let d = BlockMatcher::new(params(7, 16))
            .unwrap()
            .compute(&img, &img)
            .unwrap();
        assert!(
            d.data().iter().all(|v| !v.is_finite()),
            "flat {v} produced values"
        );
    }
}

#[test]
fn no_valid_pixel_is_zero_as_invalid_and_fixed_matches_float() {
    let left = noise(80, 30, 3);
    let right = shifted(&left, 5);
    let mut m = BlockMatcher::new(params(5, 16)).unwrap();
    let d = m.compute(&left, &right).unwrap();
    let f = m.compute_fixed(&left, &right).unwrap();
    for (a, b) in d.data().iter().zip(f.data()) {
        if a.is_finite() {
            assert_eq!(*a * 8.0, f32::from(*b));
        } else {
            assert_eq!(*b, INVALID_CODE);
        }
    }
    assert!(d.data().iter().filter(|v| v.is_finite()).count() > 1000);
}

#[test]
fn compute_equals_compute_rows_of_all_plus_speckle_filter() {
    let left = noise(70, 33, 11);
    let right = shifted(&left, 4);
    let p = params(7, 16);
    let mut m = BlockMatcher::new(p.clone()).unwrap();
    let full = m.compute(&left, &right).unwrap();
    let mut rows = m.compute_rows(&left, &right, 0..33).unwrap();
    filter_speckles(&mut rows, p.speckle_size, p.speckle_range_px);
    assert_eq!(full.data().len(), rows.data().len());
    for (a, b) in full.data().iter().zip(rows.data()) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
}

#[test]
fn bad_parameters_and_inputs_are_clear_errors() {
    let p = |w, r| BlockMatcher::new(params(w, r));
    assert!(matches!(p(4, 16), Err(MatchError::Param { .. })));
    assert!(matches!(p(23, 16), Err(MatchError::Param { .. })));
    assert!(matches!(p(9, 0), Err(MatchError::Param { .. })));
    let too_many = BlockMatcher::new(MatcherParams {
        threads: parallax_matcher::THREADS_MAX + 1,
        ..params(9, 16)
    });
    assert!(
        matches!(&too_many, Err(e) if e.to_string().contains("threads")),
        "a thread-count typo must be an error, not a pool of that size"
    );
    let img = GrayImage::new(30, 8, 1);
    let mut m = p(9, 16).unwrap();
    assert!(matches!(
        m.compute(&img, &img),
        Err(MatchError::ImageTooSmall { .. })
    ));
    let img = GrayImage::new(20, 20, 1);
    let mut m = p(5, 32).unwrap();
    let e = m.compute(&img, &img).unwrap_err();
    assert!(e.to_string().contains("wider than the image"), "{e}");
    let other = GrayImage::new(21, 20, 1);
    assert!(matches!(
        m.compute(&img, &other),
        Err(MatchError::SizeMismatch { .. })
    ));
    let mut m = p(5, 8).unwrap();
    assert!(matches!(
        m.compute_rows(&img, &img, 10..30),
        Err(MatchError::Rows { .. })
    ));
}

#[test]
fn memory_is_reported_and_stable_across_frames() {
    let left = noise(64, 24, 5);
    let right = shifted(&left, 3);
    let mut m = BlockMatcher::new(params(5, 16)).unwrap();
    assert_eq!(m.memory_bytes(), 0);
    let mut out = m.compute(&left, &right).unwrap();
    let bytes = m.memory_bytes();
    assert!(bytes > 64 * 24 * 2, "{bytes}");
    m.compute_into(&left, &right, &mut out).unwrap();
    assert_eq!(m.memory_bytes(), bytes);
}

fn run(simd: Simd, p: &MatcherParams, l: &GrayImage, r: &GrayImage) -> Vec<u32> {
    let mut m = BlockMatcher::with_simd(p.clone(), simd).unwrap();
    let d = m.compute_rows(l, r, 0..l.height()).unwrap();
    d.data().iter().map(|v| v.to_bits()).collect()
}

/// Cap of the unfiltered map in `simd_equals_scalar`: enough prefilter levels that
/// exact cost ties (rejected even with uniqueness 0) stay rare.
const RAW_CAP_MIN: u8 = 16;

fn simd_paths() -> Vec<Simd> {
    [Simd::Portable, Simd::Sse41, Simd::Avx2, Simd::Avx512]
        .into_iter()
        .filter(|s| s.is_supported())
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Every SIMD path equals the scalar path bit for bit, with the chosen filters
    /// and with every filter off (a map that is mostly valid, so one differing
    /// winner, cost or sub-pixel value anywhere in the kernel fails the test).
    #[test]
    fn simd_equals_scalar(
        w in 24usize..90, h in 6usize..28, seed in any::<u64>(), shift in 0usize..20,
        half in 2usize..7, range in 1usize..50, min_d in -8i32..8,
        pre in 0usize..3, cap in 1u8..64, uniq in 0u32..30, tex in 0u32..40, lr in -1i32..3,
        full in any::<bool>(),
    ) {
        let window = (2 * half + 1).min(21);
        prop_assume!(w >= window && h >= window && range <= w);
        let left = noise(w, h, seed);
        let right = shifted(&left, shift);
        let p = MatcherParams {
            correlation_window_size: window,
            min_disparity: min_d,
            disparity_range: range,
            prefilter: [Prefilter::Xsobel, Prefilter::Normalized, Prefilter::Log][pre],
            prefilter_cap: cap,
            uniqueness_ratio: uniq,
            texture_threshold: tex,
            lr_max_diff: lr,
            lr_check: if full { LrCheck::Full } else { LrCheck::Claims },
            ..MatcherParams::default()
        };
        let raw = MatcherParams {
            uniqueness_ratio: 0,
            texture_threshold: 0,
            lr_max_diff: -1,
            prefilter_cap: cap.max(RAW_CAP_MIN),
            ..p.clone()
        };
        let truth = run(Simd::Scalar, &p, &left, &right);
        let raw_truth = run(Simd::Scalar, &raw, &left, &right);
        // where the true shift is searched and the range is not cut by the left
        // edge, the unfiltered map is mostly valid
        let rad = window / 2;
        let x0 = (i64::from(min_d) + range as i64 + rad as i64).max(rad as i64) as usize;
        let in_range = (min_d..min_d + range as i32).contains(&(shift as i32));
        if in_range && x0 + rad < w {
            let cols = x0..w - rad;
            let valid = (0..h)
                .flat_map(|y| cols.clone().map(move |x| y * w + x))
                .filter(|&i| f32::from_bits(raw_truth[i]).is_finite())
                .count();
            let inner = cols.len() * h;
            prop_assert!(valid * 2 >= inner, "raw map only {} of {} valid", valid, inner);
        }
        for simd in simd_paths() {
            prop_assert_eq!(&run(simd, &p, &left, &right), &truth, "{:?}", simd);
            prop_assert_eq!(&run(simd, &raw, &left, &right), &raw_truth, "{:?} raw", simd);
        }
    }

    /// Any band of rows equals the same rows of a full frame, for any thread count.
    #[test]
    fn rows_are_bit_identical_to_full_frame(
        seed in any::<u64>(), y0 in 0usize..30, len in 0usize..30, threads in 1usize..4,
    ) {
        let (w, h) = (60, 30);
        let y1 = (y0 + len).min(h);
        let left = noise(w, h, seed);
        let right = shifted(&left, 6);
        let p = MatcherParams { threads, ..params(7, 16) };
        let mut m = BlockMatcher::new(p.clone()).unwrap();
        let full = m.compute_rows(&left, &right, 0..h).unwrap();
        let part = m.compute_rows(&left, &right, y0..y1).unwrap();
        let mut single = BlockMatcher::new(MatcherParams { threads: 1, ..p }).unwrap();
        let one = single.compute_rows(&left, &right, 0..h).unwrap();
        prop_assert_eq!(part.height(), y1 - y0);
        for (i, y) in (y0..y1).enumerate() {
            let a: Vec<u32> = part.row(i).iter().map(|v| v.to_bits()).collect();
            let b: Vec<u32> = full.row(y).iter().map(|v| v.to_bits()).collect();
            prop_assert_eq!(a, b, "row {}", y);
        }
        prop_assert_eq!(full, one);
    }
}

#[test]
fn real_pair_is_accurate_where_ground_truth_exists() {
    let Some(dir) = shared_data_or_skip("middlebury2003/cones") else {
        return;
    };
    let left = load_gray(dir.join("im2.png")).unwrap();
    let right = load_gray(dir.join("im6.png")).unwrap();
    let gt = load_gray(dir.join("disp2.png")).unwrap();
    let d = BlockMatcher::new(MatcherParams::default())
        .unwrap()
        .compute(&left, &right)
        .unwrap();
    let (mut n, mut est, mut bad) = (0usize, 0usize, 0usize);
    for (v, g) in d.data().iter().zip(gt.data()) {
        if *g == 0 {
            continue;
        }
        n += 1;
        if v.is_finite() {
            est += 1;
            bad += usize::from((v - f32::from(*g) / 4.0).abs() > 2.0);
        }
    }
    // measured (full LR check, default): density ~80 %, bad-2 est ~2.7 % (StereoBM: 73 %, 3.1 %)
    assert!(est * 100 > n * 75, "density {est} of {n}");
    assert!(bad * 100 < est * 5, "bad {bad} of {est}");
}

/// Left-shifted right view whose rectangle `x0..x1` x `y0..y1` is unrelated noise:
/// matching there gives scattered disparities, so the speckle filter has work.
fn half_garbage(left: &GrayImage, d: usize, seed: u64, rect: [usize; 4]) -> GrayImage {
    let junk = noise(left.width(), left.height(), seed ^ 0x5555);
    let [x0, x1, y0, y1] = rect;
    Image::from_fn(left.width(), left.height(), |x, y| {
        if (x0..x1).contains(&x) && (y0..y1).contains(&y) {
            junk.get(x, y)
        } else {
            left.get((x + d).min(left.width() - 1), y)
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The speckle filter runs per band (threads) and per host band (distributed split)
    /// and still equals the whole-frame filter bit for bit.
    #[test]
    fn banded_speckle_filter_equals_whole_frame(
        w in 40usize..90, h in 12usize..60, seed in any::<u64>(), threads in 1usize..5,
        hosts in 1usize..4, size in prop::sample::select(vec![4usize, 30, 100, 400]),
    ) {
        let left = noise(w, h, seed);
        let right = half_garbage(&left, 5, seed, [w / 4, w * 3 / 4, h / 5, h * 4 / 5]);
        let p = MatcherParams {
            threads,
            speckle_size: size,
            speckle_range_px: 1.0,
            uniqueness_ratio: 0,
            texture_threshold: 0,
            ..params(7, 16)
        };
        let mut one = BlockMatcher::new(MatcherParams { threads: 1, ..p.clone() }).unwrap();
        let mut truth = one.compute_rows(&left, &right, 0..h).unwrap();
        let unfiltered = truth.clone();
        filter_speckles(&mut truth, size, 1.0);
        let mut m = BlockMatcher::new(p).unwrap();
        let full = m.compute(&left, &right).unwrap();
        prop_assert_eq!(&full, &truth);
        // distributed split: bands pasted together, then the seams settled
        let starts: Vec<usize> = (0..hosts).map(|i| i * h / hosts).collect();
        let mut merged = unfiltered.clone();
        for (i, &y0) in starts.iter().enumerate() {
            let y1 = starts.get(i + 1).copied().unwrap_or(h);
            let band = m.compute_rows_speckled(&left, &right, y0..y1).unwrap();
            merged.data_mut()[y0 * w..y1 * w].copy_from_slice(band.data());
        }
        let mut scratch = SpeckleScratch::default();
        filter_speckles_seams(&mut merged, size, 1.0, &starts, &mut scratch);
        prop_assert_eq!(&merged, &truth);
    }
}

/// The property above is not vacuous: on that scene the filter removes pixels.
#[test]
fn garbage_rectangle_gives_speckles() {
    let left = noise(80, 48, 3);
    let right = half_garbage(&left, 5, 3, [20, 60, 10, 38]);
    let p = MatcherParams {
        uniqueness_ratio: 0,
        texture_threshold: 0,
        speckle_size: 100,
        ..params(7, 16)
    };
    let mut m = BlockMatcher::new(p).unwrap();
    let raw = m.compute_rows(&left, &right, 0..48).unwrap();
    let filtered = m.compute(&left, &right).unwrap();
    let removed = raw
        .data()
        .iter()
        .zip(filtered.data())
        .filter(|(a, b)| a.is_finite() && !b.is_finite())
        .count();
    assert!(removed > 50, "{removed}");
}

/// The rows `r` of `img` as an image of their own.
fn crop_rows(img: &GrayImage, r: std::ops::Range<usize>) -> GrayImage {
    Image::from_fn(img.width(), r.len(), |x, y| img.get(x, y + r.start))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Matching only `input_rows` of the pair (a distributed worker's crop) gives the rows'
    /// disparities bit for bit, with every prefilter and window, speckled or not.
    #[test]
    fn input_rows_crop_gives_the_same_rows(
        seed in any::<u64>(), h in 13usize..50, y0 in 0usize..50, len in 1usize..20,
        window in prop::sample::select(vec![5usize, 9, 13]),
        prefilter in prop::sample::select(vec![Prefilter::Xsobel, Prefilter::Normalized, Prefilter::Log]),
        prefilter_size in prop::sample::select(vec![5usize, 9, 21]),
    ) {
        let w = 64;
        let y0 = y0 % h;
        let rows = y0..(y0 + len).min(h);
        let left = noise(w, h, seed);
        let right = half_garbage(&left, 5, seed, [10, 40, h / 4, h * 3 / 4]);
        let p = MatcherParams {
            prefilter,
            prefilter_size,
            uniqueness_ratio: 5,
            ..params(window, 16)
        };
        let mut m = BlockMatcher::new(p.clone()).unwrap();
        let crop = p.input_rows(rows.clone(), h);
        prop_assert!(crop.start <= rows.start && rows.end <= crop.end && crop.end <= h);
        prop_assert!(crop.len() >= window.min(h));
        let (lc, rc) = (crop_rows(&left, crop.clone()), crop_rows(&right, crop.clone()));
        let local = rows.start - crop.start..rows.end - crop.start;
        let full = m.compute_rows_speckled(&left, &right, rows.clone()).unwrap();
        let part = m.compute_rows_speckled(&lc, &rc, local.clone()).unwrap();
        prop_assert_eq!(&part, &full);
        let full = m.compute_rows(&left, &right, rows).unwrap();
        let part = m.compute_rows(&lc, &rc, local).unwrap();
        prop_assert_eq!(&part, &full);
    }
}

/// A high-contrast foreground strip (disparity 20, left columns 60..100) in front of
/// a background (disparity 4) that is faint noise or flat grey.
fn strip_scene(flat_background: bool) -> (GrayImage, GrayImage, impl Fn(usize) -> f32) {
    let (w, h) = (160, 48);
    let (d_fg, d_bg, fg_cols) = (20usize, 4usize, 60..100usize);
    let strong = noise(w + 32, h, 11);
    let faint = noise(w + 32, h, 23);
    let bg = move |u: usize, y: usize| {
        if flat_background {
            128
        } else {
            120 + faint.get(u, y) / 16
        }
    };
    let fg = move |u: usize, y: usize| strong.get(u, y);
    let cols = fg_cols.clone();
    let left = Image::from_fn(w, h, |x, y| {
        if cols.contains(&x) {
            fg(x, y)
        } else {
            bg(x, y)
        }
    });
    let cols = fg_cols.clone();
    let right = Image::from_fn(w, h, |x, y| {
        if cols.contains(&(x + d_fg)) {
            fg(x + d_fg, y)
        } else {
            bg(x + d_bg, y)
        }
    });
    let truth = move |x: usize| {
        if fg_cols.contains(&x) {
            d_fg as f32
        } else {
            d_bg as f32
        }
    };
    (left, right, truth)
}

/// Edge refinement removes most of the foreground fattened into the background,
/// whether the background is matched (a depth edge) or rejected (flat: run ends).
#[test]
fn edge_refinement_removes_foreground_fattening() {
    for flat in [false, true] {
        let (left, right, truth) = strip_scene(flat);
        let count = |refine_edges: bool| {
            let p = MatcherParams {
                refine_edges,
                speckle_size: 0,
                ..params(9, 32)
            };
            let d = BlockMatcher::new(p)
                .unwrap()
                .compute(&left, &right)
                .unwrap();
            let (mut fattened, mut bad, mut valid) = (0usize, 0usize, 0usize);
            for y in 0..d.height() {
                for x in 0..d.width() {
                    let v = d.get(x, y);
                    if !v.is_finite() {
                        continue;
                    }
                    valid += 1;
                    let t = truth(x);
                    bad += usize::from((v - t).abs() > 2.0);
                    // foreground disparity two or more pixels outside the strip
                    let outside = x + 2 <= 60 || x >= 101;
                    fattened += usize::from(outside && t < 10.0 && (v - 20.0).abs() <= 2.0);
                }
            }
            (fattened, bad, valid)
        };
        let (off, on) = (count(false), count(true));
        // (fattened 2+ px outside the strip, bad, valid)
        assert!(
            off.0 >= 100,
            "flat {flat}: the scene should fatten: {off:?}"
        );
        assert!(
            on.0 * 2 <= off.0,
            "flat {flat}: fattening off {off:?} on {on:?}"
        );
        let (removed, fixed) = (off.2.saturating_sub(on.2), off.1.saturating_sub(on.1));
        assert!(
            fixed * 2 >= removed,
            "flat {flat}: most removed pixels must have been wrong: off {off:?} on {on:?}"
        );
    }
}
