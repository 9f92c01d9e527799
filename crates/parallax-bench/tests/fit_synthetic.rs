//! The fits recover known α, β and exponents from synthetic results.

mod common;

use common::{clocked, law_ms, paper_sizes, report, Law};
use parallax_bench::{
    fit_all, fit_scaling, AlphaBetaMode, ClockedReport, FitReport, ImageSize, StageFit,
    STAGE_STEREO, STAGE_TOTAL,
};

fn laws() -> Vec<Law> {
    vec![
        Law {
            stage: "rectify",
            alpha_ms_per_ns: 1.5,
            beta_ms: 0.2,
            exponent: 1.0,
        },
        Law {
            stage: "disparity",
            alpha_ms_per_ns: 20.0,
            beta_ms: 3.0,
            exponent: 1.0,
        },
        Law {
            stage: "point_cloud",
            alpha_ms_per_ns: 4.0,
            beta_ms: 1.0,
            exponent: 1.0,
        },
        Law {
            stage: "terrain",
            alpha_ms_per_ns: 6.0,
            beta_ms: 2.0,
            exponent: 0.5,
        },
    ]
}

const CLOCKS_MHZ: [f64; 3] = [700.0, 1000.0, 2600.0];

/// One report of `laws` per clock of `CLOCKS_MHZ`; `noise(c, i)` (ms) is added to the i-th
/// result's minimum at the c-th clock.
fn per_clock(laws: &[Law], noise: impl Fn(usize, usize) -> f64) -> Vec<ClockedReport> {
    CLOCKS_MHZ
        .iter()
        .enumerate()
        .map(|(c, &mhz)| {
            clocked(
                &format!("{mhz}.json"),
                report(mhz, &paper_sizes(), laws, |i| noise(c, i)),
            )
        })
        .collect()
}

/// A single noiseless report of `laws` at 2600 MHz.
fn one_clock(laws: &[Law]) -> Vec<ClockedReport> {
    vec![clocked(
        "one.json",
        report(2600.0, &paper_sizes(), laws, |_| 0.0),
    )]
}

/// The α, β fit of `stage` at 320x240.
fn fit_at_320x240<'a>(fit: &'a FitReport, stage: &str) -> &'a StageFit {
    fit.fits
        .iter()
        .find(|f| f.stage == stage && f.size == "320x240")
        .unwrap()
}

#[test]
fn recovers_alpha_beta_per_size_and_stage() {
    let laws = laws();
    let inputs = per_clock(&laws, |_, _| 0.0);
    let fit = fit_all(&inputs, AlphaBetaMode::LeastSquares, None).unwrap();
    // 4 sizes × (4 stages + stereo + total)
    assert_eq!(fit.fits.len(), 4 * 6);
    for f in &fit.fits {
        let size = ImageSize::new(f.columns, f.rows);
        let in_row = |l: &&Law| match f.stage.as_str() {
            STAGE_TOTAL => true,
            STAGE_STEREO => l.stage != "terrain",
            s => l.stage == s,
        };
        let scale = |l: &Law| (size.pixels() as f64 / 76_800.0).powf(l.exponent);
        let alpha: f64 = laws
            .iter()
            .filter(in_row)
            .map(|l| l.alpha_ms_per_ns * scale(l))
            .sum();
        let beta: f64 = laws
            .iter()
            .filter(in_row)
            .map(|l| l.beta_ms * scale(l))
            .sum();
        assert!((f.alpha_ms_per_ns - alpha).abs() < 1e-9 * alpha, "{f:?}");
        assert!((f.beta_ms - beta).abs() < 1e-9 * beta.max(1.0), "{f:?}");
        assert!(f.residual_ms < 1e-9);
        assert_eq!(f.points, 3);
    }
}

#[test]
fn recovers_exponents_and_judges_eq8() {
    let laws = laws();
    let inputs = per_clock(&laws, |_, _| 0.0);
    let scaling = fit_scaling(&inputs).unwrap();
    let k = |stage: &str| scaling.iter().find(|s| s.stage == stage).unwrap();
    assert!((k("disparity").exponent - 1.0).abs() < 1e-9);
    assert!(k("disparity").holds_eq8);
    assert!((k("terrain").exponent - 0.5).abs() < 1e-9);
    assert!(!k("terrain").holds_eq8);
    assert!((k(STAGE_STEREO).exponent - 1.0).abs() < 1e-9);
    // The total mixes k = 1 and k = 0.5: strictly between.
    let total = k(STAGE_TOTAL).exponent;
    assert!(total > 0.5 && total < 1.0, "{total}");
    assert!(k(STAGE_TOTAL).residual_ln > 0.0);
    assert_eq!(k("rectify").sizes, 4);
}

#[test]
fn scaling_needs_only_one_clock() {
    let laws = laws();
    let inputs = one_clock(&laws);
    let fit = fit_all(&inputs, AlphaBetaMode::Skip, None).unwrap();
    assert!(fit.fits.is_empty());
    let terrain = fit.scaling.iter().find(|s| s.stage == "terrain").unwrap();
    assert!((terrain.exponent - 0.5).abs() < 1e-9);
    // Terrain factor at 320x240 = (stereo + terrain) / stereo.
    let tf = fit.terrain_factor.unwrap();
    let size = ImageSize::new(320, 240);
    let stereo: f64 = laws[..3].iter().map(|l| law_ms(l, 2600.0, size)).sum();
    let terrain_ms = law_ms(&laws[3], 2600.0, size);
    assert_eq!(tf.size, "320x240");
    assert!((tf.factor - (stereo + terrain_ms) / stereo).abs() < 1e-12);
}

#[test]
fn noisy_points_leave_a_residual_and_stay_close() {
    let laws = laws();
    // Deterministic ±0.05 ms noise, different per clock.
    let inputs = per_clock(&laws, |c, i| {
        if (i + c).is_multiple_of(2) {
            0.05
        } else {
            -0.05
        }
    });
    let fit = fit_all(&inputs, AlphaBetaMode::LeastSquares, None).unwrap();
    let d = fit_at_320x240(&fit, "disparity");
    assert!(d.residual_ms > 0.0 && d.residual_ms < 0.06, "{d:?}");
    assert!((d.alpha_ms_per_ns - 20.0).abs() < 0.2, "{d:?}");
    assert!((d.beta_ms - 3.0).abs() < 0.2, "{d:?}");
}

#[test]
fn one_clock_with_beta_assumed_zero_gives_alpha_through_the_origin() {
    let compute_bound = [Law {
        stage: "disparity",
        alpha_ms_per_ns: 20.0,
        beta_ms: 0.0,
        exponent: 1.0,
    }];
    let inputs = one_clock(&compute_bound);
    let fit = fit_all(&inputs, AlphaBetaMode::AssumeBetaZero, None).unwrap();
    assert!(fit.beta_assumed_zero);
    let d = fit_at_320x240(&fit, "disparity");
    assert!((d.alpha_ms_per_ns - 20.0).abs() < 1e-9, "{d:?}");
    assert_eq!(d.beta_ms, 0.0);
    // With a real β the assumption folds it into α: α' = T / T_clk.
    let laws = laws();
    let inputs = one_clock(&laws);
    let fit = fit_all(&inputs, AlphaBetaMode::AssumeBetaZero, None).unwrap();
    let r = fit_at_320x240(&fit, "rectify");
    let t_clk_ns = 1000.0 / 2600.0;
    let expected = (1.5 * t_clk_ns + 0.2) / t_clk_ns;
    assert!((r.alpha_ms_per_ns - expected).abs() < 1e-9, "{r:?}");
    assert!(fit.notes.iter().any(|n| n.contains("β assumed 0")));
}
