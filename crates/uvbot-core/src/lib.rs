//! Shared vocabulary of uvbot: geometry aliases, unit conversions, and the
//! [`LineOfSight`] trait that lets the dose model ask the scene about shadows
//! without depending on it.
//!
//! Units: SI everywhere inside uvbot (metres, seconds, watts, W/m² for
//! irradiance, J/m² for dose). The conversions here are the only place
//! mJ/cm² and µW/cm² appear; they are used at input parsing and in reports.
//!
//! This crate owns no algorithms beyond the pose algebra of the plane
//! ([`Pose2`]).

mod pose;

pub use pose::{pose_as_array, poses_as_arrays, EstimatedPose, Pose2, TruePose};

/// A point in 3D, metres.
pub type Point3 = nalgebra::Point3<f64>;
/// A vector in 3D, metres (or unitless when a direction).
pub type Vector3 = nalgebra::Vector3<f64>;
/// A unit vector in 3D.
pub type UnitVector3 = nalgebra::Unit<nalgebra::Vector3<f64>>;
/// A rigid transform; by convention named `world_from_body`.
pub type Isometry3 = nalgebra::Isometry3<f64>;
/// A rotation in 3D.
pub type UnitQuaternion = nalgebra::UnitQuaternion<f64>;

/// 1 mJ/cm² = 10 J/m².
pub const J_PER_M2_PER_MJ_PER_CM2: f64 = 10.0;
/// 1 µW/cm² = 0.01 W/m².
pub const W_PER_M2_PER_UW_PER_CM2: f64 = 0.01;

/// Converts a dose in mJ/cm² to J/m².
///
/// ```
/// assert_eq!(uvbot_core::dose_j_per_m2(22.0), 220.0);
/// ```
pub fn dose_j_per_m2(dose_mj_per_cm2: f64) -> f64 {
    dose_mj_per_cm2 * J_PER_M2_PER_MJ_PER_CM2
}

/// Converts a dose in J/m² to mJ/cm².
pub fn dose_mj_per_cm2(dose_j_per_m2: f64) -> f64 {
    dose_j_per_m2 / J_PER_M2_PER_MJ_PER_CM2
}

/// Converts an irradiance in W/m² to µW/cm².
///
/// ```
/// assert!((uvbot_core::irradiance_uw_per_cm2(1.0) - 100.0).abs() < 1e-12);
/// ```
pub fn irradiance_uw_per_cm2(irradiance_w_per_m2: f64) -> f64 {
    irradiance_w_per_m2 / W_PER_M2_PER_UW_PER_CM2
}

/// A duration for people: `42 s`, `24 min 26 s`, `6 h 06 min` (rounded to
/// the second, then to the minute from an hour on).
///
/// ```
/// use uvbot_core::format_duration as f;
/// assert_eq!(f(42.4), "42 s");
/// assert_eq!(f(1466.0), "24 min 26 s");
/// assert_eq!(f(21983.0), "6 h 06 min");
/// assert_eq!(f(-3.0), "0 s");
/// ```
pub fn format_duration(duration_secs: f64) -> String {
    let total = duration_secs.max(0.0).round() as u64;
    match total {
        t if t < 60 => format!("{t} s"),
        t if t < 3600 => format!("{} min {:02} s", t / 60, t % 60),
        t => {
            let minutes = (t as f64 / 60.0).round() as u64;
            format!("{} h {:02} min", minutes / 60, minutes % 60)
        }
    }
}

/// Formats seconds as `mm:ss` (minutes may exceed 59), as the paper's tables do.
///
/// ```
/// assert_eq!(uvbot_core::format_mm_ss(1466.0), "24:26");
/// ```
pub fn format_mm_ss(duration_secs: f64) -> String {
    let total = duration_secs.max(0.0).round() as u64;
    format!("{:02}:{:02}", total / 60, total % 60)
}

/// Answers whether the straight segment between two points is free of
/// opaque geometry. Implemented by the scene (ray casts against its BVH);
/// the dose model only sees this trait.
pub trait LineOfSight: Sync {
    /// `true` when nothing opaque lies strictly between `from` and `to`.
    fn is_clear(&self, from: &Point3, to: &Point3) -> bool;

    /// Fills `out` with axis-aligned boxes `[min, max]` that hold every
    /// opaque thing a segment from near `p` into the open half-space in
    /// front of the plane through `p` with unit normal `n` could meet. A
    /// segment there whose bounding box meets none of them is clear, with no
    /// ray cast: what lies wholly behind the plane (the object `p` is on,
    /// when it is convex) is left out. The default holds everything in one
    /// box, so nothing is known clear without [`LineOfSight::is_clear`].
    fn occluders_in_front(&self, _p: &Point3, _n: &UnitVector3, out: &mut Vec<[Point3; 2]>) {
        out.clear();
        out.push([
            Point3::from(Vector3::repeat(f64::NEG_INFINITY)),
            Point3::from(Vector3::repeat(f64::INFINITY)),
        ]);
    }
}

/// Whether two axis-aligned boxes `[min, max]` meet (closed, with a margin
/// of `margin_m` on each side).
pub fn boxes_meet(a: &[Point3; 2], b: &[Point3; 2], margin_m: f64) -> bool {
    (0..3).all(|k| a[0][k] <= b[1][k] + margin_m && b[0][k] <= a[1][k] + margin_m)
}

/// A world with nothing in it: every line of sight is clear.
#[derive(Debug, Clone, Copy, Default)]
pub struct EmptyWorld;

impl LineOfSight for EmptyWorld {
    fn is_clear(&self, _from: &Point3, _to: &Point3) -> bool {
        true
    }
    fn occluders_in_front(&self, _p: &Point3, _n: &UnitVector3, out: &mut Vec<[Point3; 2]>) {
        out.clear();
    }
}

/// Returns a unit vector orthogonal to `v` (any one; deterministic).
pub fn any_orthogonal(v: &Vector3) -> Vector3 {
    let helper = if v.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    v.cross(&helper).normalize()
}

/// Writes a file whole or not at all: the bytes go to a temporary file
/// beside it, which is then renamed over `path`, so an interrupted run
/// leaves no half-written file (at most a `.tmp` one beside it).
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Reads a whole input file that must be a regular file of at most
/// `max_bytes`: a FIFO, a device (`/dev/zero`) or a folder is refused before
/// anything is read (a FIFO would block, a device never end), and so is a
/// file larger than the cap (checked on its size, then on what is read, in
/// case it grows). The error's message says which and is meant to follow
/// the path.
pub fn read_regular_file(path: &std::path::Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(invalid(
            "is not a regular file (a folder, FIFO or device); expected a file".into(),
        ));
    }
    let too_big = |n: u64| {
        invalid(format!(
            "is {n} bytes; expected at most {max_bytes} bytes for this kind of file"
        ))
    };
    if meta.len() > max_bytes {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?
        .take(max_bytes + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// Makes sure files can be written into `dir` (creating it), before any
/// work is done: the error says which folder and why.
pub fn check_output_dir(dir: &std::path::Path) -> Result<(), String> {
    if dir.exists() && !dir.is_dir() {
        return Err(format!(
            "output folder {} is a file, not a folder",
            dir.display()
        ));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create the output folder {}: {e}", dir.display()))?;
    let probe = dir.join(format!(".uvbot-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .map_err(|e| format!("cannot write into the output folder {}: {e}", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// The angle wrapped into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}
