//! CARMEN laser logs (text, optionally gzip): the `FLASER` lines
//!
//! ```text
//! FLASER n r1 … rn  x y θ  odom_x odom_y odom_θ  ipc_timestamp ipc_host logger_timestamp
//! ```
//!
//! `n` ranges (m) spread evenly over 180°, the first beam at −90° (the
//! robot's right), then the laser's pose. The angular step is π/(n − 1)
//! when `n` is odd (181, 361: both ends measured) and π/n when even (180,
//! 360), as CARMEN's own tools and GMapping read them. `PARAM
//! robot_frontlaser_offset` (m, the laser ahead of the robot's centre) is
//! read when present. Other message types are skipped; lines starting with
//! `#` are comments.
//!
//! Time is the `ipc_timestamp`, from the first scan. Some logs print it
//! with six significant digits (`1.13486e+09`), so that it does not
//! increase from scan to scan; then time counts scans, one second each,
//! and [`CarmenLog::time_from_index`] says so.

use std::io::Read;
use std::path::Path;

use uvbot_core::Pose2;

/// One laser scan of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogScan {
    /// 1-based line of the log.
    pub line: usize,
    /// Seconds from the first scan.
    pub t_s: f64,
    /// Ranges, m.
    pub ranges: Vec<f64>,
    /// The laser's pose `[x, y, θ]` (the log's corrected pose), m, rad.
    pub laser_pose: Pose2,
}

impl LogScan {
    /// The first beam's angle (−π/2) and the step between beams, rad.
    pub fn angles(&self) -> (f64, f64) {
        let n = self.ranges.len();
        let step = if n % 2 == 1 {
            std::f64::consts::PI / (n - 1).max(1) as f64
        } else {
            std::f64::consts::PI / n as f64
        };
        (-std::f64::consts::FRAC_PI_2, step)
    }
}

/// A log's scans.
#[derive(Debug, Clone, PartialEq)]
pub struct CarmenLog {
    /// The file read.
    pub file: String,
    /// The scans, in order.
    pub scans: Vec<LogScan>,
    /// The laser ahead of the robot's centre, m (`robot_frontlaser_offset`, else 0).
    pub laser_forward_m: f64,
    /// The timestamps did not increase: `t_s` counts scans.
    pub time_from_index: bool,
}

impl CarmenLog {
    /// The robot's (chassis) pose of a scan: the laser pose moved back by
    /// the laser offset.
    pub fn chassis_pose(&self, scan: &LogScan) -> Pose2 {
        let Pose2 {
            x_m: x,
            y_m: y,
            yaw_rad: th,
        } = scan.laser_pose;
        let f = self.laser_forward_m;
        Pose2::new(x - f * th.cos(), y - f * th.sin(), th)
    }
}

/// What can go wrong reading a log.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be read.
    #[error("{file}: {error}")]
    Io {
        /// The file.
        file: String,
        /// Why.
        error: std::io::Error,
    },
    /// A line is malformed.
    #[error("{file}:{line}: {message}")]
    Line {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What was wrong and what was expected.
        message: String,
    },
    /// The log as a whole cannot be used.
    #[error("{file}: {message}")]
    Log {
        /// The file.
        file: String,
        /// Why.
        message: String,
    },
}

/// Most beams per scan accepted.
pub const MAX_BEAMS: usize = 10_000;
/// Largest file accepted once decompressed, bytes.
pub const MAX_BYTES: u64 = 2 << 30;
/// Most scans a log may hold: the bytes' cap bounds what is read, this one
/// the work of replaying it (a day of scans at 2 Hz; a 9 MB gzip of short
/// lines can inflate to over a million).
pub const MAX_SCANS: usize = 200_000;

/// Reads a log, gzip-compressed (by its magic bytes) or plain.
pub fn read_log(path: &Path) -> Result<CarmenLog, LogError> {
    let file = path.display().to_string();
    let io = |error| LogError::Io {
        file: file.clone(),
        error,
    };
    let raw = uvbot_core::read_regular_file(path, MAX_BYTES).map_err(io)?;
    let mut bytes = Vec::new();
    if raw.starts_with(&[0x1f, 0x8b]) {
        flate2::read::MultiGzDecoder::new(raw.as_slice())
            .take(MAX_BYTES)
            .read_to_end(&mut bytes)
            .map_err(|e| LogError::Log {
                file: file.clone(),
                message: format!("not a readable gzip file: {e}"),
            })?;
    } else {
        bytes = raw;
    }
    parse_log(&file, &bytes)
}

/// Parses a log's text; `file` names it in errors.
pub fn parse_log(file: &str, bytes: &[u8]) -> Result<CarmenLog, LogError> {
    let err = |line: usize, message: String| LogError::Line {
        file: file.to_string(),
        line,
        message,
    };
    let mut scans = Vec::new();
    let mut stamps = Vec::new();
    let mut laser_forward_m = 0.0;
    for (k, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = k + 1;
        let text = std::str::from_utf8(raw)
            .map_err(|_| err(line, "is not UTF-8 text; expected a CARMEN log line".into()))?;
        let mut fields = text.split_whitespace();
        match fields.next() {
            Some("FLASER") => {
                let f: Vec<&str> = fields.collect();
                if scans.len() == MAX_SCANS {
                    return Err(err(
                        line,
                        format!(
                            "is FLASER line {}; a log may hold at most {MAX_SCANS} (split it)",
                            MAX_SCANS + 1
                        ),
                    ));
                }
                let (scan, stamp) = parse_flaser(&f).map_err(|m| err(line, m))?;
                scans.push(LogScan { line, ..scan });
                stamps.push(stamp);
            }
            Some("PARAM") => {
                let f: Vec<&str> = fields.collect();
                if f.first() == Some(&"robot_frontlaser_offset") {
                    laser_forward_m = number(&f, 1, "robot_frontlaser_offset value (m)")
                        .map_err(|m| err(line, m))?;
                    if laser_forward_m.abs() > 10.0 {
                        return Err(err(
                            line,
                            format!("robot_frontlaser_offset is {laser_forward_m} m; expected within ±10 m"),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    if scans.len() < 2 {
        return Err(LogError::Log {
            file: file.to_string(),
            message: format!(
                "holds {} FLASER line(s); expected at least 2 laser scans",
                scans.len()
            ),
        });
    }
    let increasing = stamps.windows(2).all(|w| w[1] > w[0]);
    for (k, s) in scans.iter_mut().enumerate() {
        s.t_s = if increasing {
            stamps[k] - stamps[0]
        } else {
            k as f64
        };
    }
    Ok(CarmenLog {
        file: file.to_string(),
        scans,
        laser_forward_m,
        time_from_index: !increasing,
    })
}

fn number(f: &[&str], k: usize, what: &str) -> Result<f64, String> {
    let Some(s) = f.get(k) else {
        return Err(format!(
            "ends after {} field(s); expected the {what}",
            f.len() + 1
        ));
    };
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!(
            "field {} is `{s}`; expected the {what}, a finite number",
            k + 2
        )),
    }
}

/// The fields after `FLASER`: the scan (line and time left 0) and its timestamp.
fn parse_flaser(f: &[&str]) -> Result<(LogScan, f64), String> {
    let n = f.first().ok_or("FLASER without a beam count")?;
    let n: usize = n
        .parse()
        .ok()
        .filter(|&n| (2..=MAX_BEAMS).contains(&n))
        .ok_or_else(|| {
            format!("beam count is `{n}`; expected a whole number from 2 to {MAX_BEAMS}")
        })?;
    let mut ranges = Vec::with_capacity(n);
    for k in 1..=n {
        let r = number(f, k, &format!("range of beam {k} of {n} (m)"))?;
        if r < 0.0 {
            return Err(format!(
                "field {} (range of beam {k}) is {r}; expected a range ≥ 0 m",
                k + 2
            ));
        }
        ranges.push(r);
    }
    let pose = [
        number(f, n + 1, "laser x (m)")?,
        number(f, n + 2, "laser y (m)")?,
        number(f, n + 3, "laser θ (rad)")?,
    ];
    for (k, what) in [
        (n + 4, "odometry x"),
        (n + 5, "odometry y"),
        (n + 6, "odometry θ"),
    ] {
        number(f, k, what)?;
    }
    let stamp = number(f, n + 7, "ipc timestamp (s)")?;
    // no more than the count, n ranges, the laser pose (3), the odometry pose (3), the
    // ipc timestamp, the ipc host, the logger timestamp
    if f.len() > n + 10 {
        return Err(format!(
            "holds {} field(s) after FLASER; a beam count of {n} needs {} (the count, {n} ranges, \
             laser x y θ, odometry x y θ, ipc timestamp, ipc host, logger timestamp)",
            f.len(),
            n + 10
        ));
    }
    number(f, n + 9, "logger timestamp (s)")?;
    if pose[0].abs() > 1e5 || pose[1].abs() > 1e5 {
        return Err(format!(
            "the laser pose ({}, {}) is more than 100 km from the origin; expected metres",
            pose[0], pose[1]
        ));
    }
    let scan = LogScan {
        line: 0,
        t_s: 0.0,
        ranges,
        laser_pose: Pose2::new(pose[0], pose[1], uvbot_core::wrap_angle(pose[2])),
    };
    Ok((scan, stamp))
}
