//! The paper's configuration equations (Wagner et al. 2002, eq. 1-18; clean forms in SPEC.md).
//!
//! This module owns every equation, each written once as a pure function with its equation
//! number in the doc comment and its units in its argument names. Everything else in the crate
//! (the report, the sweep, the plots, the acuity model) composes these functions.

/// Standard gravity g, m/s² (eq. 3).
pub const GRAVITY_M_S2: f64 = 9.81;
/// Bytes per disparity value: SVS stores disparity as a 2-byte short (eq. 8, Table 3).
pub const DISPARITY_BYTES_PER_PIXEL: u64 = 2;
/// Columns per row of the paper's 4:3 images (eq. 7).
pub const COLUMNS_PER_ROW: f64 = 4.0 / 3.0;
/// The paper's α for a Mobile Pentium III at 320x240 (eq. 17), ms/ns.
pub const PAPER_ALPHA_MS_PER_NS: f64 = 49.53;
/// The paper's β for a Mobile Pentium III at 320x240 (eq. 17), ms.
pub const PAPER_BETA_MS: f64 = 7.17;
/// The resolution (columns) at which the paper measured α and β (Table 2).
pub const PAPER_REFERENCE_COLUMNS: u32 = 320;
/// The paper's assumed response-time multiplier with terrain modelling (eq. 18).
pub const PAPER_TERRAIN_FACTOR: f64 = 3.0;
/// Nyquist: to detect obstacles of height h_obs the sensor must resolve h_obs / 2 (Section 7).
pub const NYQUIST_RESOLVE_FRACTION: f64 = 0.5;
/// A maneuver coefficient below this value means the kinematic regime (eq. 3, after Kelly).
pub const KINEMATIC_LIMIT: f64 = 1.0;
/// Nanoseconds per microsecond-megahertz: T_clk [ns] = 1000 / f [MHz].
const NS_PER_MHZ_INVERSE: f64 = 1000.0;
/// Milliseconds per second.
const MS_PER_S: f64 = 1000.0;

/// CPU clock period T_clk in ns from the clock frequency in MHz.
pub fn clock_period_ns(clock_mhz: f64) -> f64 {
    NS_PER_MHZ_INVERSE / clock_mhz
}

/// Eq. 1: response distance D_response = v · T_response (m).
pub fn response_distance_m(velocity_m_s: f64, response_time_ms: f64) -> f64 {
    velocity_m_s * response_time_ms / MS_PER_S
}

/// Eq. 3: maneuver coefficient s = v / (2 µ g (T_response + T_maneuver)) (dimensionless).
pub fn maneuver_coefficient(
    velocity_m_s: f64,
    friction: f64,
    response_time_ms: f64,
    maneuver_latency_s: f64,
) -> f64 {
    let time_s = response_time_ms / MS_PER_S + maneuver_latency_s;
    velocity_m_s / (2.0 * friction * GRAVITY_M_S2 * time_s)
}

/// Eq. 3: the robot is in the kinematic regime iff s < 1.
pub fn is_kinematic(maneuver_coefficient: f64) -> bool {
    maneuver_coefficient < KINEMATIC_LIMIT
}

/// Eq. 4 (with eq. 2, T_response ≈ T_perc): T_response = T_stereo / N + T_network (N − 1) / N (ms).
pub fn response_time_ms(stereo_time_ms: f64, network_time_ms: f64, cpus: u32) -> f64 {
    let n = f64::from(cpus);
    stereo_time_ms / n + network_time_ms * (n - 1.0) / n
}

/// Eq. 5: single-CPU stereo latency T_stereo = α · T_clk + β (ms).
pub fn stereo_time_ms(alpha_ms_per_ns: f64, clock_period_ns: f64, beta_ms: f64) -> f64 {
    alpha_ms_per_ns * clock_period_ns + beta_ms
}

/// Eq. 6 (eq. 1 ∘ 4 ∘ 5): D_response = v (α T_clk + β + T_network (N − 1)) / N (m).
pub fn stereo_response_distance_m(
    velocity_m_s: f64,
    alpha_ms_per_ns: f64,
    clock_period_ns: f64,
    beta_ms: f64,
    network_time_ms: f64,
    cpus: u32,
) -> f64 {
    let t_stereo_ms = stereo_time_ms(alpha_ms_per_ns, clock_period_ns, beta_ms);
    response_distance_m(
        velocity_m_s,
        response_time_ms(t_stereo_ms, network_time_ms, cpus),
    )
}

/// Eq. 18 generalised: the response time with terrain modelling is `terrain_factor` times the
/// stereo-only response time of eq. 4 (the paper assumes terrain = 2x stereo, factor 3; a factor
/// of 1 is eq. 6 unchanged) (ms).
pub fn terrain_response_time_ms(stereo_response_time_ms: f64, terrain_factor: f64) -> f64 {
    terrain_factor * stereo_response_time_ms
}

/// Eq. 7: rows of a 4:3 image, N_row = 3/4 · N_col (rounded to whole rows).
pub fn rows_for_columns(columns: u32) -> u32 {
    (f64::from(columns) / COLUMNS_PER_ROW).round() as u32
}

/// Eq. 8: disparity map size in bytes, N_col · N_row · 2.
pub fn disparity_map_bytes(columns: u32, rows: u32) -> u64 {
    u64::from(columns) * u64::from(rows) * DISPARITY_BYTES_PER_PIXEL
}

/// Eq. 8: the factor by which T_network, α and β scale from a reference map size to another,
/// (size / reference size)^exponent. The paper's law is exponent = 1 (linear in map size, which
/// is (N_col / N_col,ref)² for 4:3 images); a measured exponent may replace it.
pub fn map_size_scale(
    columns: u32,
    rows: u32,
    reference_columns: u32,
    reference_rows: u32,
    exponent: f64,
) -> f64 {
    let ratio = disparity_map_bytes(columns, rows) as f64
        / disparity_map_bytes(reference_columns, reference_rows) as f64;
    ratio.powf(exponent)
}

/// Eq. 9: the minimum field of view (deg) that sees the robot's full width W at the response
/// distance, Γ ≥ 2 atan(W / (2 sqrt(H² + (D_response + y_sensor)²))).
pub fn fov_min_width_deg(
    width_m: f64,
    camera_height_m: f64,
    response_distance_m: f64,
    sensor_to_front_m: f64,
) -> f64 {
    let range_m = camera_height_m.hypot(response_distance_m + sensor_to_front_m);
    (2.0 * (width_m / (2.0 * range_m)).atan()).to_degrees()
}

/// Eq. 10: the minimum field of view (deg) that sees the tightest arc up to 90° of turn,
/// Γ ≥ 2 atan(2 R_min / (2 sqrt(H² + (R_min − (y_R − y_sensor))²))).
pub fn fov_min_maneuver_deg(
    min_turn_radius_m: f64,
    camera_height_m: f64,
    origin_to_front_m: f64,
    sensor_to_front_m: f64,
) -> f64 {
    let ahead_m = min_turn_radius_m - (origin_to_front_m - sensor_to_front_m);
    let range_m = camera_height_m.hypot(ahead_m);
    (2.0 * (2.0 * min_turn_radius_m / (2.0 * range_m)).atan()).to_degrees()
}

/// Focal length in pixels of a camera with `columns` columns and horizontal field of view
/// `fov_deg`, f = N_col / (2 tan(Γ/2)) (the pinhole relation behind eq. 11 and 12).
pub fn focal_length_px(columns: u32, fov_deg: f64) -> f64 {
    f64::from(columns) / (2.0 * (fov_deg.to_radians() / 2.0).tan())
}

/// Eq. 11: the smallest height resolvable at range d (m),
/// h_min(d) ≈ d² · 2 tan(Γ/2) · Δdisp / (b · N_col) = d² Δdisp / (b f).
pub fn min_resolvable_height_m(
    range_m: f64,
    fov_deg: f64,
    disparity_step_px: f64,
    baseline_m: f64,
    columns: u32,
) -> f64 {
    range_m * range_m * disparity_step_px / (baseline_m * focal_length_px(columns, fov_deg))
}

/// Eq. 12: the slant detection range (m) for objects of height h, the inverse of eq. 11,
/// d_max = sqrt(h · b · N_col / (2 tan(Γ/2) · Δdisp)) = sqrt(h b f / Δdisp).
pub fn detection_range_m(
    height_m: f64,
    baseline_m: f64,
    columns: u32,
    fov_deg: f64,
    disparity_step_px: f64,
) -> f64 {
    (height_m * baseline_m * focal_length_px(columns, fov_deg) / disparity_step_px).sqrt()
}

/// Eq. 12 (on the ground): y_max = sqrt(d_max² − H²) (m); 0 when the slant range does not reach
/// the ground.
pub fn ground_range_m(slant_range_m: f64, camera_height_m: f64) -> f64 {
    (slant_range_m * slant_range_m - camera_height_m * camera_height_m)
        .max(0.0)
        .sqrt()
}

/// Eq. 13: the ground range the stereo must reach to see obstacles on the tightest arc,
/// y_max ≥ R_min − (y_R − y_sensor) (m).
pub fn required_ground_range_m(
    min_turn_radius_m: f64,
    origin_to_front_m: f64,
    sensor_to_front_m: f64,
) -> f64 {
    min_turn_radius_m - (origin_to_front_m - sensor_to_front_m)
}

/// Eq. 15-16 inverted: the power coefficient χ = P_cpu · T_clk (W·ns) of a CPU drawing
/// `power_w` at period `clock_period_ns`.
pub fn power_coefficient_w_ns(power_w: f64, clock_period_ns: f64) -> f64 {
    power_w * clock_period_ns
}

/// Eq. 15-16: power of one CPU, P_cpu = χ / T_clk (W).
pub fn cpu_power_w(chi_w_ns: f64, clock_period_ns: f64) -> f64 {
    chi_w_ns / clock_period_ns
}

/// Eq. 14 (with eq. 15-16): computing power P_computing = N · P_cpu = χ N / T_clk (W).
pub fn computing_power_w(chi_w_ns: f64, cpus: u32, clock_period_ns: f64) -> f64 {
    f64::from(cpus) * cpu_power_w(chi_w_ns, clock_period_ns)
}
