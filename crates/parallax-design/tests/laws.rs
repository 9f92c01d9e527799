//! Property tests of the laws the equations imply.

use parallax_design::equations as eq;
use parallax_design::{evaluate, presets, Robot};
use proptest::prelude::*;

fn robot(alpha: f64, beta: f64, network: f64, cpus: u32, velocity: f64) -> Robot {
    let mut r = presets::hyperion();
    r.compute.alpha_ms_per_ns = alpha;
    r.compute.beta_ms = beta;
    r.compute.network_ms = network;
    r.compute.cpus = cpus;
    r.robot.velocity_m_s = velocity;
    r
}

proptest! {
    #[test]
    fn d_response_falls_as_clock_rises(
        alpha in 0.1f64..200.0, beta in 0.0f64..50.0, network in 0.0f64..100.0,
        cpus in 1u32..9, velocity in 0.05f64..5.0,
        mhz in 50.0f64..3000.0, factor in 1.01f64..4.0,
    ) {
        let mut slow = robot(alpha, beta, network, cpus, velocity);
        slow.compute.clock_mhz = mhz;
        let mut fast = slow.clone();
        fast.compute.clock_mhz = mhz * factor;
        prop_assert!(slow.validate().is_ok() && fast.validate().is_ok());
        prop_assert!(evaluate(&fast).d_response_m < evaluate(&slow).d_response_m);
    }

    #[test]
    fn y_max_grows_with_columns_and_baseline(
        columns in 20u32..2000, more_columns in 1u32..2000,
        baseline in 0.05f64..1.0, more_baseline in 0.01f64..1.0,
        fov in 20.0f64..150.0,
    ) {
        let y_max = |cols: u32, b: f64| {
            let mut r = presets::hyperion();
            r.camera.columns = cols;
            r.camera.rows = eq::rows_for_columns(cols).max(1);
            r.camera.baseline_m = b;
            r.camera.fov_deg = Some(fov);
            evaluate(&r)
        };
        let base = y_max(columns, baseline);
        for bigger in [y_max(columns + more_columns, baseline), y_max(columns, baseline + more_baseline)] {
            prop_assert!(bigger.d_max_m > base.d_max_m);
            prop_assert!(bigger.y_max_m >= base.y_max_m);
            if bigger.d_max_m > r_height() {
                prop_assert!(bigger.y_max_m > base.y_max_m);
            }
        }
    }

    #[test]
    fn h_min_grows_with_range(
        range in 0.1f64..50.0, more in 0.01f64..50.0, fov in 10.0f64..170.0,
        step in 0.01f64..1.0, baseline in 0.01f64..2.0, columns in 16u32..4000,
    ) {
        let near = eq::min_resolvable_height_m(range, fov, step, baseline, columns);
        let far = eq::min_resolvable_height_m(range + more, fov, step, baseline, columns);
        prop_assert!(far > near);
        // Eq. 12 inverts eq. 11.
        let back = eq::detection_range_m(near, baseline, columns, fov, step);
        prop_assert!((back - range).abs() < 1e-9 * range.max(1.0));
    }

    #[test]
    fn power_is_linear_in_cpus(cpus in 1u32..64, watts in 0.5f64..100.0, mhz in 50.0f64..5000.0) {
        let mut one = presets::hyperion();
        one.compute.clock_mhz = mhz;
        one.compute.power_w = Some(watts);
        let mut many = one.clone();
        many.compute.cpus = cpus;
        let (p1, pn) = (evaluate(&one).power_w, evaluate(&many).power_w);
        prop_assert!((pn - f64::from(cpus) * p1).abs() < 1e-9 * pn);
        prop_assert!((p1 - watts).abs() < 1e-9 * watts);
    }

    #[test]
    fn without_network_n_cpus_divide_response_time(cpus in 1u32..16, alpha in 0.1f64..100.0) {
        let one = robot(alpha, 1.0, 0.0, 1, 0.3);
        let many = robot(alpha, 1.0, 0.0, cpus, 0.3);
        let expected = evaluate(&one).t_response_ms / f64::from(cpus);
        prop_assert!((evaluate(&many).t_response_ms - expected).abs() < 1e-9 * expected);
    }
}

fn r_height() -> f64 {
    presets::hyperion().camera.height_m
}
