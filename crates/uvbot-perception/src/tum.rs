//! A TUM RGB-D benchmark folder (Sturm et al., IROS 2012): `camera.yaml`, the colour/depth pairs
//! (`associations.txt`, or `rgb.txt` + `depth.txt` associated within 20 ms as TUM's
//! `associate.py` does), and camera-to-world poses (`groundtruth_at_rgb.txt`, or `groundtruth.txt`
//! interpolated at each colour time: linear position, slerp rotation).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::PerceptionError;

/// The depth camera's pinhole model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct Camera {
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Focal length along x, px.
    pub fx: f64,
    /// Focal length along y, px.
    pub fy: f64,
    /// Principal point x, px.
    pub cx: f64,
    /// Principal point y, px.
    pub cy: f64,
    /// Depth PNG value per metre (TUM: 5000).
    pub depth_scale: f64,
}

/// One colour/depth pair with the camera's pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Colour timestamp, s.
    pub t_rgb: f64,
    /// Colour image.
    pub rgb: PathBuf,
    /// Depth timestamp, s.
    pub t_depth: f64,
    /// Depth image (16-bit PNG).
    pub depth: PathBuf,
    /// Camera to world (optical frame: x right, y down, z forward).
    pub world_from_camera: Isometry3<f64>,
}

/// A sequence read from a folder.
#[derive(Debug, Clone)]
pub struct Sequence {
    /// The folder.
    pub dir: PathBuf,
    /// Intrinsics and depth scale.
    pub camera: Camera,
    /// The frames, in time order.
    pub frames: Vec<Frame>,
}

/// Largest colour–depth time difference for an association, s (TUM's `associate.py`).
pub const MAX_ASSOCIATION_S: f64 = 0.02;
/// Largest gap between the two mocap poses a pose is interpolated between, s.
pub const MAX_POSE_GAP_S: f64 = 0.1;

fn io(path: &Path, e: impl std::fmt::Display) -> PerceptionError {
    PerceptionError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

fn parse_err(path: &Path, line: usize, reason: impl Into<String>) -> PerceptionError {
    PerceptionError::Parse {
        path: path.to_path_buf(),
        line,
        reason: reason.into(),
    }
}

/// The non-comment lines of a TUM list, with their 1-based numbers, split into words.
fn rows(path: &Path) -> Result<Vec<(usize, Vec<String>)>, PerceptionError> {
    let text = read_text(path, 64 << 20)?;
    Ok(text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| (i + 1, l.split_whitespace().map(str::to_string).collect()))
        .collect())
}

/// A regular file of at most `max_bytes` as UTF-8 text.
fn read_text(path: &Path, max_bytes: u64) -> Result<String, PerceptionError> {
    let bytes = uvbot_core::read_regular_file(path, max_bytes).map_err(|e| io(path, e))?;
    String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..good].iter().filter(|&&b| b == b'\n').count() + 1;
        parse_err(path, line, format!("byte {good} is not UTF-8 text"))
    })
}

fn number(path: &Path, line: usize, field: &str, w: &str) -> Result<f64, PerceptionError> {
    w.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| parse_err(path, line, format!("{field} `{w}` is not a number")))
}

/// Reads `camera.yaml`.
pub fn read_camera(path: &Path) -> Result<Camera, PerceptionError> {
    let text = read_text(path, 1 << 20)?;
    #[derive(serde::Deserialize)]
    struct File {
        width: u32,
        height: u32,
        fx: f64,
        fy: f64,
        cx: f64,
        cy: f64,
        depth_scale: f64,
    }
    let f: File = serde_norway::from_str(&text).map_err(|e| {
        let line = e.location().map_or(1, |l| l.line());
        parse_err(
            path,
            line,
            format!("{e} (expected width, height, fx, fy, cx, cy, depth_scale)"),
        )
    })?;
    // the line a key is on, for the errors
    let line_of = |key: &str| {
        text.lines()
            .position(|l| l.trim_start().starts_with(&format!("{key}:")))
            .map_or(1, |k| k + 1)
    };
    if f.width == 0 || f.height == 0 {
        let key = if f.width == 0 { "width" } else { "height" };
        return Err(parse_err(
            path,
            line_of(key),
            "width and height must be positive",
        ));
    }
    let positive = [("fx", f.fx), ("fy", f.fy), ("depth_scale", f.depth_scale)];
    if let Some((name, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(parse_err(
            path,
            line_of(name),
            format!("{name} is {v}; expected a positive number"),
        ));
    }
    // the principal point lies on the image
    for (name, v, size) in [("cx", f.cx, f.width), ("cy", f.cy, f.height)] {
        if !(v.is_finite() && (0.0..=size as f64).contains(&v)) {
            return Err(parse_err(
                path,
                line_of(name),
                format!("{name} is {v}; expected a pixel coordinate from 0 to {size} (the principal point lies on the image)"),
            ));
        }
    }
    Ok(Camera {
        width: f.width,
        height: f.height,
        fx: f.fx,
        fy: f.fy,
        cx: f.cx,
        cy: f.cy,
        depth_scale: f.depth_scale,
    })
}

/// `(time, file)` rows of `rgb.txt` / `depth.txt`.
fn stamped_files(path: &Path) -> Result<Vec<(f64, String)>, PerceptionError> {
    rows(path)?
        .into_iter()
        .map(|(n, w)| match w.as_slice() {
            [t, f, ..] => Ok((number(path, n, "timestamp", t)?, f.clone())),
            _ => Err(parse_err(path, n, "expected `timestamp filename`")),
        })
        .collect()
}

/// The colour/depth pairs: `associations.txt`, else the closest pairs of the two lists within
/// [`MAX_ASSOCIATION_S`], each image used once, best matches first.
fn associations(dir: &Path) -> Result<Vec<(f64, String, f64, String)>, PerceptionError> {
    let path = dir.join("associations.txt");
    if path.is_file() {
        return rows(&path)?
            .into_iter()
            .map(|(n, w)| match w.as_slice() {
                [t0, f0, t1, f1, ..] => Ok((
                    number(&path, n, "colour timestamp", t0)?,
                    f0.clone(),
                    number(&path, n, "depth timestamp", t1)?,
                    f1.clone(),
                )),
                _ => Err(parse_err(
                    &path,
                    n,
                    "expected `t_rgb rgb_file t_depth depth_file`",
                )),
            })
            .collect();
    }
    let (rgb_path, depth_path) = (dir.join("rgb.txt"), dir.join("depth.txt"));
    if !rgb_path.is_file() || !depth_path.is_file() {
        return Err(io(
            dir,
            "neither associations.txt nor both rgb.txt and depth.txt are there",
        ));
    }
    let (rgb, depth) = (stamped_files(&rgb_path)?, stamped_files(&depth_path)?);
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, (t0, _)) in rgb.iter().enumerate() {
        for (j, (t1, _)) in depth.iter().enumerate() {
            let d = (t0 - t1).abs();
            if d < MAX_ASSOCIATION_S {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut used_rgb, mut used_depth) = (vec![false; rgb.len()], vec![false; depth.len()]);
    let mut out = Vec::new();
    for (_, i, j) in pairs {
        if !used_rgb[i] && !used_depth[j] {
            used_rgb[i] = true;
            used_depth[j] = true;
            out.push((rgb[i].0, rgb[i].1.clone(), depth[j].0, depth[j].1.clone()));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// `(time, pose)` rows of a TUM trajectory (`t tx ty tz qx qy qz qw`, camera to world).
pub fn read_trajectory(path: &Path) -> Result<Vec<(f64, Isometry3<f64>)>, PerceptionError> {
    let mut out: Vec<(f64, Isometry3<f64>)> = Vec::new();
    for (n, w) in rows(path)? {
        if w.len() < 8 {
            return Err(parse_err(
                path,
                n,
                "expected `timestamp tx ty tz qx qy qz qw`",
            ));
        }
        let names = ["timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"];
        let v: Vec<f64> = (0..8)
            .map(|i| number(path, n, names[i], &w[i]))
            .collect::<Result<_, _>>()?;
        let q = Quaternion::new(v[7], v[4], v[5], v[6]);
        if (q.norm() - 1.0).abs() > 0.01 {
            return Err(parse_err(
                path,
                n,
                format!("the quaternion's norm is {:.4}; expected 1", q.norm()),
            ));
        }
        if let Some(last) = out.last() {
            if v[0] <= last.0 {
                return Err(parse_err(path, n, "timestamps must increase"));
            }
        }
        let pose = Isometry3::from_parts(
            Translation3::new(v[1], v[2], v[3]),
            UnitQuaternion::from_quaternion(q),
        );
        out.push((v[0], pose));
    }
    Ok(out)
}

/// The pose at `t`: a sample within 1 ms, else interpolated between the two samples around it
/// when they are at most [`MAX_POSE_GAP_S`] apart.
fn pose_at(traj: &[(f64, Isometry3<f64>)], t: f64) -> Result<Isometry3<f64>, String> {
    let i = traj.partition_point(|s| s.0 < t);
    let near = |k: usize| traj.get(k).filter(|s| (s.0 - t).abs() <= 1e-3);
    if let Some(s) = near(i).or_else(|| i.checked_sub(1).and_then(near)) {
        return Ok(s.1);
    }
    if i == 0 || i == traj.len() {
        return Err(format!(
            "no pose at t = {t:.6}: the trajectory runs from {:.6} to {:.6}",
            traj[0].0,
            traj[traj.len() - 1].0
        ));
    }
    let (a, b) = (&traj[i - 1], &traj[i]);
    if b.0 - a.0 > MAX_POSE_GAP_S {
        return Err(format!(
            "no pose at t = {t:.6}: the trajectory has a {:.3} s gap there (from {:.6} to {:.6})",
            b.0 - a.0,
            a.0,
            b.0
        ));
    }
    let s = (t - a.0) / (b.0 - a.0);
    let tr = a.1.translation.vector.lerp(&b.1.translation.vector, s);
    let rot = a.1.rotation.slerp(&b.1.rotation, s);
    Ok(Isometry3::from_parts(Translation3::from(tr), rot))
}

/// Reads a TUM folder: camera, pairs and poses; every image file is checked to exist.
pub fn read_sequence(dir: &Path) -> Result<Sequence, PerceptionError> {
    if !dir.is_dir() {
        return Err(io(dir, "not a folder"));
    }
    let camera = read_camera(&dir.join("camera.yaml"))?;
    let pairs = associations(dir)?;
    let (traj_path, exact) = match dir.join("groundtruth_at_rgb.txt") {
        p if p.is_file() => (p, true),
        _ => (dir.join("groundtruth.txt"), false),
    };
    let traj = read_trajectory(&traj_path)?;
    if traj.is_empty() {
        return Err(io(&traj_path, "no poses"));
    }
    let mut frames = Vec::new();
    for (t_rgb, rgb, t_depth, depth) in pairs {
        let pose = pose_at(&traj, t_rgb).map_err(|r| {
            let how = if exact {
                " (groundtruth_at_rgb.txt must hold every colour time)"
            } else {
                ""
            };
            io(&traj_path, format!("{r}{how}"))
        })?;
        let (rgb, depth) = (dir.join(rgb), dir.join(depth));
        for f in [&rgb, &depth] {
            if !f.is_file() {
                return Err(io(f, "the frame's image is missing"));
            }
        }
        frames.push(Frame {
            t_rgb,
            rgb,
            t_depth,
            depth,
            world_from_camera: pose,
        });
    }
    if frames.is_empty() {
        return Err(io(dir, "no colour/depth pairs"));
    }
    Ok(Sequence {
        dir: dir.to_path_buf(),
        camera,
        frames,
    })
}

/// A depth image in metres (0 where there is no reading), row-major.
#[derive(Debug, Clone)]
pub struct DepthImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Depth per pixel, m; 0 = none.
    pub m: Vec<f32>,
}

impl DepthImage {
    /// Depth at a pixel, m (0 = none).
    pub fn at(&self, u: u32, v: u32) -> f32 {
        self.m[(v * self.width + u) as usize]
    }
}

/// Reads a 16-bit depth PNG, checking its size against the camera.
pub fn read_depth(path: &Path, camera: &Camera) -> Result<DepthImage, PerceptionError> {
    let bad = |reason: String| PerceptionError::Image {
        path: path.to_path_buf(),
        reason,
    };
    let img = image::open(path).map_err(|e| bad(format!("not a readable depth PNG: {e}")))?;
    let img = match img {
        image::DynamicImage::ImageLuma16(i) => i,
        other => {
            return Err(bad(format!(
                "a depth image must be 16-bit grey; this is {:?}",
                other.color()
            )))
        }
    };
    if img.dimensions() != (camera.width, camera.height) {
        return Err(bad(format!(
            "is {}×{} px; camera.yaml says {}×{}",
            img.width(),
            img.height(),
            camera.width,
            camera.height
        )));
    }
    let scale = camera.depth_scale as f32;
    let m = img.as_raw().iter().map(|&v| v as f32 / scale).collect();
    Ok(DepthImage {
        width: img.width(),
        height: img.height(),
        m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_between_samples_are_interpolated_and_gaps_refused() {
        let p = |x: f64| Isometry3::translation(x, 0.0, 0.0);
        let traj = vec![(0.0, p(0.0)), (0.01, p(1.0)), (0.5, p(2.0))];
        let mid = pose_at(&traj, 0.005).expect("between samples");
        assert!((mid.translation.x - 0.5).abs() < 1e-12);
        assert_eq!(
            pose_at(&traj, 0.5004).expect("within 1 ms").translation.x,
            2.0
        );
        let gap = pose_at(&traj, 0.2).expect_err("a 0.49 s gap");
        assert!(gap.contains("0.490 s gap"), "{gap}");
        assert!(pose_at(&traj, 0.6)
            .expect_err("after the end")
            .contains("runs from"));
    }
}
