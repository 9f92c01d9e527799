//! Evaluating the configuration equations for one robot ([`evaluate`]) into a [`DesignReport`]
//! (the JSON object of `parallax design --json`) and its human rendering ([`format_report`]).

use serde::Serialize;

use crate::acuity;
use crate::equations as eq;
use crate::robot::Robot;

/// Which rule chose the field of view used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FovSource {
    /// `camera.fov_deg` was given.
    Given,
    /// Eq. 9 with D_response = 0 (pointed cameras: the widest case, as the paper's eq. 20).
    Eq9Static,
    /// The larger of eq. 9 (D_response = 0) and eq. 10 (fixed cameras).
    Eq9Eq10,
}

impl FovSource {
    /// Short description for the human report.
    pub fn describe(self) -> &'static str {
        match self {
            FovSource::Given => "camera.fov_deg",
            FovSource::Eq9Static => "minimum of eq. 9 at D_response = 0",
            FovSource::Eq9Eq10 => "minimum of eq. 9 (D_response = 0) and eq. 10",
        }
    }
}

/// Every performance parameter of one configuration; numbers in the units their names say.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignReport {
    /// Eq. 9 with the computed D_response (deg).
    pub fov_min_width_deg: f64,
    /// Eq. 9 with D_response = 0 (deg), the paper's eq. 20.
    pub fov_min_width_static_deg: f64,
    /// Eq. 10 (deg), the paper's eq. 19.
    pub fov_min_maneuver_deg: f64,
    /// The field of view the camera must have: eq. 9 (computed D_response) when pointed, the
    /// larger of eq. 9 and eq. 10 otherwise (deg).
    pub fov_required_deg: f64,
    /// The field of view used (deg).
    pub fov_deg: f64,
    /// Where `fov_deg` came from.
    pub fov_source: FovSource,
    /// fov_deg ≥ fov_required_deg.
    pub meets_fov: bool,
    /// N_col.
    pub columns: u32,
    /// N_row.
    pub rows: u32,
    /// Eq. 8: N_col · N_row · 2.
    pub disparity_map_bytes: u64,
    /// Eq. 8: factor applied to the reference α, β (and, linearly, T_network).
    pub map_scale: f64,
    /// CPU clock (MHz).
    pub clock_mhz: f64,
    /// T_clk (ns).
    pub clock_period_ns: f64,
    /// N.
    pub cpus: u32,
    /// α scaled to this map size (ms/ns).
    pub alpha_ms_per_ns: f64,
    /// β scaled to this map size (ms).
    pub beta_ms: f64,
    /// T_network scaled to this map size (ms).
    pub network_ms: f64,
    /// Eq. 5: T_stereo on one CPU (ms).
    pub t_stereo_ms: f64,
    /// Eq. 4: stereo-only response time on N CPUs (ms).
    pub t_response_stereo_ms: f64,
    /// Response-time multiplier for terrain modelling (1 = eq. 6, 3 = eq. 18).
    pub terrain_factor: f64,
    /// T_response including terrain modelling (ms).
    pub t_response_ms: f64,
    /// Eq. 6 / 18: D_response (m).
    pub d_response_m: f64,
    /// Eq. 3: s; null when friction or maneuver latency is unknown.
    pub maneuver_coefficient: Option<f64>,
    /// Eq. 3: s < 1; null when s is unknown.
    pub kinematic: Option<bool>,
    /// h_obs / 2, the height that must be resolved (m).
    pub h_resolve_m: f64,
    /// Δdisp (px).
    pub disparity_step_px: f64,
    /// f = N_col / (2 tan(Γ/2)) (px).
    pub focal_length_px: f64,
    /// Eq. 12: slant detection range for h_resolve (m).
    pub d_max_m: f64,
    /// Eq. 12: ground detection range (m).
    pub y_max_m: f64,
    /// Eq. 13: R_min − (y_R − y_sensor) (m).
    pub y_max_required_m: f64,
    /// y_max ≥ y_max_required.
    pub meets_y_max: bool,
    /// Eq. 11 at the slant range of y_max_required: the height resolved where it must be (m).
    pub h_min_at_required_m: f64,
    /// χ (W·ns).
    pub chi_w_ns: f64,
    /// Eq. 15: one CPU (W).
    pub power_cpu_w: f64,
    /// Eq. 14: all CPUs (W).
    pub power_w: f64,
    /// Acuity model: the disparity noise σ it used (px): `camera.disparity_noise_px`, or the
    /// block matcher's σ measured on the rendered scenes when that key is absent.
    pub disparity_noise_px: f64,
    /// Acuity model: Δ_eff = sqrt(Δdisp² + (k σ)²) (px).
    pub disparity_effective_px: f64,
    /// Acuity model: the matcher's measured density it used (`camera.disparity_density`),
    /// null when not given.
    pub disparity_density: Option<f64>,
    /// Acuity model: ρ, from `disparity_density` when given, else the fitted one.
    pub point_density: f64,
    /// Acuity model: ground range to which 12.5 cm cells get at least 3 points (m).
    pub known_range_acuity_m: f64,
    /// Acuity model: slant obstacle-detection range (m), the nearer of the points-per-cell and
    /// the noise limits.
    pub d_max_noise_m: f64,
    /// Acuity model: ground obstacle-detection range (m), to compare with eq. 12's `y_max_m`.
    pub y_max_noise_m: f64,
    /// Same as `y_max_noise_m` (the name the fidelity study uses).
    pub y_max_acuity_m: f64,
}

/// Evaluates eq. 1-18 for a validated robot.
pub fn evaluate(robot: &Robot) -> DesignReport {
    let (vehicle, camera, compute) = (&robot.robot, &robot.camera, &robot.compute);
    let clock_period_ns = compute.clock_period_ns();
    let map_bytes_scale = eq::map_size_scale(
        camera.columns,
        camera.rows,
        compute.reference_columns,
        compute.reference_rows(),
        1.0,
    );
    let map_scale = eq::map_size_scale(
        camera.columns,
        camera.rows,
        compute.reference_columns,
        compute.reference_rows(),
        compute.scaling_exponent.unwrap_or(1.0),
    );
    let alpha_ms_per_ns = compute.alpha_ms_per_ns * map_scale;
    let beta_ms = compute.beta_ms * map_scale;
    let network_ms = compute.network_ms * map_bytes_scale;
    let t_stereo_ms = eq::stereo_time_ms(alpha_ms_per_ns, clock_period_ns, beta_ms);
    let t_response_stereo_ms = eq::response_time_ms(t_stereo_ms, network_ms, compute.cpus);
    let t_response_ms = eq::terrain_response_time_ms(t_response_stereo_ms, compute.terrain_factor);
    let d_response_m = eq::response_distance_m(vehicle.velocity_m_s, t_response_ms);
    let maneuver_coefficient = match (vehicle.friction, vehicle.maneuver_latency_s) {
        (Some(mu), Some(t_s)) => Some(eq::maneuver_coefficient(
            vehicle.velocity_m_s,
            mu,
            t_response_ms,
            t_s,
        )),
        _ => None,
    };

    let width_fov = |d_m: f64| {
        eq::fov_min_width_deg(
            vehicle.width_m,
            camera.height_m,
            d_m,
            vehicle.sensor_to_front_m,
        )
    };
    let fov_min_width_deg = width_fov(d_response_m);
    let fov_min_width_static_deg = width_fov(0.0);
    let fov_min_maneuver_deg = eq::fov_min_maneuver_deg(
        vehicle.min_turn_radius_m,
        camera.height_m,
        vehicle.origin_to_front_m,
        vehicle.sensor_to_front_m,
    );
    let (fov_required_deg, fov_default_deg, default_source) = if camera.pointed {
        (
            fov_min_width_deg,
            fov_min_width_static_deg,
            FovSource::Eq9Static,
        )
    } else {
        (
            fov_min_width_deg.max(fov_min_maneuver_deg),
            fov_min_width_static_deg.max(fov_min_maneuver_deg),
            FovSource::Eq9Eq10,
        )
    };
    let (fov_deg, fov_source) = match camera.fov_deg {
        Some(fov) => (fov, FovSource::Given),
        None => (fov_default_deg, default_source),
    };

    let h_resolve_m = vehicle.min_obstacle_height_m * eq::NYQUIST_RESOLVE_FRACTION;
    let disparity_step_px = camera.disparity_step_px();
    let d_max_m = eq::detection_range_m(
        h_resolve_m,
        camera.baseline_m,
        camera.columns,
        fov_deg,
        disparity_step_px,
    );
    let y_max_m = eq::ground_range_m(d_max_m, camera.height_m);
    let y_max_required_m = eq::required_ground_range_m(
        vehicle.min_turn_radius_m,
        vehicle.origin_to_front_m,
        vehicle.sensor_to_front_m,
    );
    let h_min_at_required_m = eq::min_resolvable_height_m(
        camera.height_m.hypot(y_max_required_m.max(0.0)),
        fov_deg,
        disparity_step_px,
        camera.baseline_m,
        camera.columns,
    );

    let chi_w_ns = compute.chi_w_ns();
    let disparity_noise_px = camera
        .disparity_noise_px
        .unwrap_or(acuity::FITTED_DISPARITY_NOISE_PX);
    let point_density = acuity::point_density(camera.disparity_density);
    let y_max_acuity_m = acuity::acuity_detection_range_with_density_m(
        h_resolve_m,
        camera.baseline_m,
        camera.columns,
        fov_deg,
        disparity_step_px,
        disparity_noise_px,
        acuity::DESIGN_MAP_CELL_M,
        camera.height_m,
        acuity::DESIGN_MIN_POINTS,
        point_density,
    );
    let known_range_acuity_m = acuity::known_range_with_density_m(
        camera.columns,
        fov_deg,
        acuity::DESIGN_MAP_CELL_M,
        camera.height_m,
        acuity::DESIGN_MIN_POINTS,
        point_density,
    );
    DesignReport {
        fov_min_width_deg,
        fov_min_width_static_deg,
        fov_min_maneuver_deg,
        fov_required_deg,
        fov_deg,
        fov_source,
        meets_fov: fov_deg >= fov_required_deg,
        columns: camera.columns,
        rows: camera.rows,
        disparity_map_bytes: eq::disparity_map_bytes(camera.columns, camera.rows),
        map_scale,
        clock_mhz: compute.clock_mhz,
        clock_period_ns,
        cpus: compute.cpus,
        alpha_ms_per_ns,
        beta_ms,
        network_ms,
        t_stereo_ms,
        t_response_stereo_ms,
        terrain_factor: compute.terrain_factor,
        t_response_ms,
        d_response_m,
        maneuver_coefficient,
        kinematic: maneuver_coefficient.map(eq::is_kinematic),
        h_resolve_m,
        disparity_step_px,
        focal_length_px: eq::focal_length_px(camera.columns, fov_deg),
        d_max_m,
        y_max_m,
        y_max_required_m,
        meets_y_max: y_max_m >= y_max_required_m,
        h_min_at_required_m,
        chi_w_ns,
        power_cpu_w: eq::cpu_power_w(chi_w_ns, clock_period_ns),
        power_w: eq::computing_power_w(chi_w_ns, compute.cpus, clock_period_ns),
        disparity_noise_px,
        disparity_effective_px: acuity::effective_disparity_step_px(
            disparity_step_px,
            disparity_noise_px,
            acuity::FITTED_SIGMA_MULTIPLIER,
        ),
        disparity_density: camera.disparity_density,
        point_density,
        known_range_acuity_m,
        d_max_noise_m: camera.height_m.hypot(y_max_acuity_m),
        y_max_noise_m: y_max_acuity_m,
        y_max_acuity_m,
    }
}

fn yes_no(ok: bool) -> &'static str {
    if ok {
        "yes"
    } else {
        "NO"
    }
}

/// The human report of `parallax design`: one line per quantity, naming its equation.
pub fn format_report(robot: &Robot, r: &DesignReport) -> String {
    let v = &robot.robot;
    let mut out = String::new();
    let mut line = |text: String| {
        out.push_str(&text);
        out.push('\n');
    };
    line(format!(
        "Configuration: {}x{} px, {} x {:.0} MHz CPU (T_clk {:.3} ns), v = {} m/s, terrain factor {}",
        r.columns, r.rows, r.cpus, r.clock_mhz, r.clock_period_ns, v.velocity_m_s, r.terrain_factor
    ));
    line(String::new());
    line("Response distance".to_string());
    line(format!(
        "  eq. 8   disparity map            {:>10} B  (scale x{:.4} from the reference map)",
        r.disparity_map_bytes, r.map_scale
    ));
    line(format!(
        "  eq. 8   alpha / beta / T_network {:>10.2} ms/ns  {:.2} ms  {:.1} ms",
        r.alpha_ms_per_ns, r.beta_ms, r.network_ms
    ));
    line(format!(
        "  eq. 5   T_stereo (1 CPU)         {:>10.1} ms",
        r.t_stereo_ms
    ));
    // labels padded to one width, so a long CPU count or terrain factor keeps the column
    line(format!(
        "  eq. 4   {:<25}{:>10.1} ms",
        format!("T_response (stereo, N={})", r.cpus),
        r.t_response_stereo_ms
    ));
    line(format!(
        "  eq. 18  {:<25}{:>10.1} ms",
        format!("T_response (x{})", r.terrain_factor),
        r.t_response_ms
    ));
    line(format!(
        "  eq. 6   D_response               {:>10.1} cm",
        r.d_response_m * 100.0
    ));
    match (r.maneuver_coefficient, r.kinematic) {
        (Some(s), Some(k)) => line(format!(
            "  eq. 3   maneuver coefficient s   {s:>10.3}     (kinematic: {})",
            yes_no(k)
        )),
        _ => line("  eq. 3   maneuver coefficient s   unknown (give robot.friction and robot.maneuver_latency_s)".to_string()),
    }
    line(String::new());
    line("Field of view".to_string());
    line(format!(
        "  eq. 9   width, D_response        {:>10.1} deg",
        r.fov_min_width_deg
    ));
    line(format!(
        "  eq. 9   width, D_response = 0    {:>10.1} deg  (paper eq. 20)",
        r.fov_min_width_static_deg
    ));
    line(format!(
        "  eq. 10  tightest arc             {:>10.1} deg  (paper eq. 19){}",
        r.fov_min_maneuver_deg,
        if robot.camera.pointed {
            "; cameras pointed: not binding"
        } else {
            ""
        }
    ));
    line(format!(
        "          used                     {:>10.1} deg  ({}; required {:.1}, met: {})",
        r.fov_deg,
        r.fov_source.describe(),
        r.fov_required_deg,
        yes_no(r.meets_fov)
    ));
    line(String::new());
    line("Detection range".to_string());
    line(format!(
        "          h_resolve = h_obs / 2    {:>10.3} m   (delta_disp = 1/{} px, f = {:.1} px)",
        r.h_resolve_m, robot.camera.subpixel, r.focal_length_px
    ));
    line(format!(
        "  eq. 12  d_max (slant)            {:>10.2} m",
        r.d_max_m
    ));
    line(format!(
        "  eq. 12  y_max (ground)           {:>10.2} m",
        r.y_max_m
    ));
    line(format!(
        "  eq. 13  y_max required           {:>10.2} m   (met: {})",
        r.y_max_required_m,
        yes_no(r.meets_y_max)
    ));
    line(format!(
        "  eq. 11  h_min at that range      {:>10.3} m",
        r.h_min_at_required_m
    ));
    line(format!(
        "  acuity  y_max with noise         {:>10.2} m   (sigma {:.2} px -> delta_eff {:.3} px; 12.5 cm cells known to {:.2} m)",
        r.y_max_acuity_m, r.disparity_noise_px, r.disparity_effective_px, r.known_range_acuity_m
    ));
    line(match r.disparity_density {
        Some(p) => format!(
            "  acuity  point density rho        {:>10.3}     (measured density {:.1} % -> rho = {} x {:.3} / {})",
            r.point_density,
            100.0 * p,
            acuity::FITTED_POINT_DENSITY,
            p,
            acuity::FITTED_MATCHER_DENSITY
        ),
        None => format!(
            "  acuity  point density rho        {:>10.3}     (fitted on rendered rock fields; camera.disparity_density sets a measured one)",
            r.point_density
        ),
    });
    line(String::new());
    line("Power".to_string());
    line(format!(
        "  eq. 16  chi                      {:>10.1} W ns",
        r.chi_w_ns
    ));
    line(format!(
        "  eq. 15  P_cpu                    {:>10.1} W",
        r.power_cpu_w
    ));
    line(format!(
        "  eq. 14  P_computing              {:>10.1} W",
        r.power_w
    ));
    out
}
