//! Robot poses over a drive ([`RobotPose`]) and TUM trajectory files: one pose a line,
//! `t x y z qx qy qz qw` (seconds, metres, unit quaternion with w last), `#` comments and
//! blank lines skipped. A pose is the robot base in the odometry frame, REP-103 axes
//! (x forward, y left, z up); the base origin is on the ground under the left camera, the
//! origin of that frame's Parallax ground frame.

use std::path::Path;

use crate::{GeometryError, PoseLineProblem, RigidTransform};

/// Largest |‖q‖ − 1| a pose's quaternion may have; within it the quaternion is normalised
/// (text files round to a few digits), beyond it the file is wrong.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// The pose of the robot base in the odometry frame at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotPose {
    time_s: f64,
    translation_m: [f64; 3],
    quaternion_xyzw: [f64; 4],
}

impl RobotPose {
    /// A pose from its TUM fields; errors unless every value is finite and the quaternion's
    /// norm is within [`QUATERNION_NORM_TOLERANCE`] of 1 (it is then normalised).
    pub fn new(
        time_s: f64,
        translation_m: [f64; 3],
        quaternion_xyzw: [f64; 4],
    ) -> Result<Self, GeometryError> {
        let finite = |name, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(GeometryError::Param {
                    name,
                    value: v.to_string(),
                    allowed: "a finite number".into(),
                })
            }
        };
        finite("time_s", time_s)?;
        for v in translation_m {
            finite("translation_m", v)?;
        }
        for v in quaternion_xyzw {
            finite("quaternion", v)?;
        }
        let norm = quaternion_xyzw.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(GeometryError::Param {
                name: "quaternion",
                value: format!("norm {norm}"),
                allowed: format!(
                    "a unit quaternion (norm within {QUATERNION_NORM_TOLERANCE} of 1)"
                ),
            });
        }
        Ok(Self {
            time_s,
            translation_m,
            quaternion_xyzw: quaternion_xyzw.map(|v| v / norm),
        })
    }

    /// A robot on flat ground at (`x_m`, `y_m`) heading `yaw_deg` (0 along odometry x,
    /// positive turning left).
    pub fn planar(time_s: f64, x_m: f64, y_m: f64, yaw_deg: f64) -> Result<Self, GeometryError> {
        let (s, c) = (yaw_deg.to_radians() / 2.0).sin_cos();
        Self::new(time_s, [x_m, y_m, 0.0], [0.0, 0.0, s, c])
    }

    /// Time stamp, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Base origin in the odometry frame, m.
    pub fn translation_m(&self) -> [f64; 3] {
        self.translation_m
    }

    /// Unit quaternion odom ← base, (x, y, z, w).
    pub fn quaternion_xyzw(&self) -> [f64; 4] {
        self.quaternion_xyzw
    }

    /// Rotation matrix odom ← base, rows.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let [x, y, z, w] = self.quaternion_xyzw;
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    /// Odometry ← base.
    pub fn odom_from_base(&self) -> RigidTransform {
        RigidTransform::new(self.rotation(), self.translation_m)
    }

    /// Odometry ← this pose's Parallax ground frame (x right, y forward, z up).
    pub fn odom_from_ground(&self) -> RigidTransform {
        self.odom_from_base()
            .compose(&RigidTransform::base_from_ground())
    }

    /// The TUM line of this pose (shortest decimals that read back to the same f64).
    pub fn to_tum_line(&self) -> String {
        let [x, y, z] = self.translation_m;
        let [qx, qy, qz, qw] = self.quaternion_xyzw;
        format!("{} {x} {y} {z} {qx} {qy} {qz} {qw}", self.time_s)
    }
}

/// Odometry ← ground frame of `pose`.
pub fn odom_from_ground(pose: &RobotPose) -> RigidTransform {
    pose.odom_from_ground()
}

/// Ground frame of `target` ← ground frame of `source`, through the odometry frame: the
/// `map_from_frame` of a map kept in the first frame's ground frame is
/// `ground_from_ground(&first, &this)`. Composed in f64, so odometry far from its origin
/// costs no precision.
pub fn ground_from_ground(target: &RobotPose, source: &RobotPose) -> RigidTransform {
    target
        .odom_from_ground()
        .inverse()
        .compose(&source.odom_from_ground())
}

const FIELDS: [&str; 8] = ["t", "x", "y", "z", "qx", "qy", "qz", "qw"];

/// Poses with the 1-based line each came from.
fn parse_numbered(text: &str, source_name: &str) -> Result<Vec<(usize, RobotPose)>, GeometryError> {
    let mut poses: Vec<(usize, RobotPose)> = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let fail = |problem| GeometryError::PoseLine {
            source_name: source_name.to_string(),
            line,
            problem,
        };
        let body = raw.trim();
        if body.is_empty() || body.starts_with('#') {
            continue;
        }
        let words: Vec<&str> = body.split_whitespace().collect();
        if words.len() != FIELDS.len() {
            return Err(fail(PoseLineProblem::FieldCount { found: words.len() }));
        }
        let mut v = [0.0f64; 8];
        for ((slot, word), field) in v.iter_mut().zip(&words).zip(FIELDS) {
            let text = word.to_string();
            *slot = word.parse().map_err(|_| {
                fail(PoseLineProblem::Number {
                    field,
                    text: text.clone(),
                })
            })?;
            if !slot.is_finite() {
                return Err(fail(PoseLineProblem::NonFinite { field, text }));
            }
        }
        let norm = v[4..].iter().map(|q| q * q).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(fail(PoseLineProblem::NonUnitQuaternion {
                norm,
                tolerance: QUATERNION_NORM_TOLERANCE,
            }));
        }
        if let Some((previous_line, previous)) = poses.last() {
            if v[0] <= previous.time_s {
                return Err(fail(PoseLineProblem::TimeNotIncreasing {
                    time_s: v[0],
                    previous_s: previous.time_s,
                    previous_line: *previous_line,
                }));
            }
        }
        let pose = RobotPose::new(v[0], [v[1], v[2], v[3]], [v[4], v[5], v[6], v[7]])?;
        poses.push((line, pose));
    }
    Ok(poses)
}

/// The poses of a TUM trajectory text; errors name `source_name`, the line and what was
/// expected (8 fields, numbers, finite, unit quaternion, increasing time).
pub fn parse_tum_poses(text: &str, source_name: &str) -> Result<Vec<RobotPose>, GeometryError> {
    Ok(parse_numbered(text, source_name)?
        .into_iter()
        .map(|(_, p)| p)
        .collect())
}

/// [`parse_tum_poses`] that also requires exactly `frames` poses, one per frame; the
/// error names the first extra pose's line, or the line the file ends at.
pub fn parse_tum_poses_for_frames(
    text: &str,
    source_name: &str,
    frames: usize,
) -> Result<Vec<RobotPose>, GeometryError> {
    let numbered = parse_numbered(text, source_name)?;
    if numbered.len() != frames {
        let detail = match numbered.get(frames) {
            Some((line, _)) => format!("line {line} holds pose {}, one too many", frames + 1),
            None => format!("the file ends at line {}", text.lines().count()),
        };
        return Err(GeometryError::PoseCount {
            source_name: source_name.to_string(),
            found: numbered.len(),
            expected: frames,
            detail,
        });
    }
    Ok(numbered.into_iter().map(|(_, p)| p).collect())
}

fn read_text(path: &Path) -> Result<String, GeometryError> {
    std::fs::read_to_string(path).map_err(|source| GeometryError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads a TUM pose file ([`parse_tum_poses`], errors naming the path).
pub fn read_tum_poses(path: &Path) -> Result<Vec<RobotPose>, GeometryError> {
    parse_tum_poses(&read_text(path)?, &path.display().to_string())
}

/// Reads a TUM pose file that must hold one pose per frame ([`parse_tum_poses_for_frames`]).
pub fn read_tum_poses_for_frames(
    path: &Path,
    frames: usize,
) -> Result<Vec<RobotPose>, GeometryError> {
    parse_tum_poses_for_frames(&read_text(path)?, &path.display().to_string(), frames)
}

/// The text of a TUM file of `poses` (a header comment, one line each). Written by the
/// caller through `parallax_image::atomic` (this crate sits below the image crate).
pub fn format_tum_poses(poses: &[RobotPose]) -> String {
    let mut out = String::from(
        "# t x y z qx qy qz qw: robot base in odom (REP-103: x forward, y left, z up)\n",
    );
    for p in poses {
        out.push_str(&p.to_tum_line());
        out.push('\n');
    }
    out
}
