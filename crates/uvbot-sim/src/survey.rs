//! Perception in the loop, in simulation: a survey of a scene (the truth) with the simulated
//! D435 ([`crate::camera`]), a simulated detector, the same perception as on real data,
//! and how what was perceived compares with the truth.
//!
//! **The simulated detector** reads which object each pixel sees (the truth; the real detector
//! runs on real images). An object covering at least `min_pixels` pixels of a frame is found
//! with probability `p_detect`; its box is the box of its pixels with each edge moved by a
//! Gaussian of σ = `box_noise` × the box's size; its class is the object's class, its hotspot
//! flag the object's; its score uniform in 0.5–0.95. A frame holds a false detection with
//! probability `p_false`: a box of 40–160 px at a random place, class `chair` (a hotspot), score
//! uniform in 0.25–0.5. Seeded per frame.

use crate::camera::{self, DepthCameraSpec, DepthFrame};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use uvbot_core::{EstimatedPose, Pose2, TruePose};
use uvbot_scene::raycast::Surface;
use uvbot_scene::Scene;

use uvbot_perception::perceive::{perceive_frames, FrameInput, PerceiveSettings, Perception};
use uvbot_perception::tum::{Camera, DepthImage};
use uvbot_perception::{Detection, PerceptionError, RiskTable};

pub mod placement;

/// The simulated detector's model (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DetectorModel {
    /// Fewest pixels (at full resolution) an object must cover to be found (400).
    pub min_pixels: usize,
    /// Probability an object in view is found (0.9).
    pub p_detect: f64,
    /// σ of each box edge's shift, as a share of the box's size (0.05).
    pub box_noise: f64,
    /// Probability of a false detection per frame (0.05).
    pub p_false: f64,
}

impl Default for DetectorModel {
    fn default() -> Self {
        DetectorModel {
            min_pixels: 400,
            p_detect: 0.9,
            box_noise: 0.05,
            p_false: 0.05,
        }
    }
}

/// How the room is surveyed.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveySettings {
    /// The camera.
    pub camera: DepthCameraSpec,
    /// Render every this-many-th pixel (2: 424 × 240 rays of the 848 × 480).
    pub stride_px: u32,
    /// Camera height on the chassis mast, m (1.3).
    pub height_m: f64,
    /// Camera pitch below the horizon, degrees (30).
    pub pitch_deg: f64,
    /// Survey places: a square lattice of this spacing over the floor, m (1.0).
    pub spacing_m: f64,
    /// Headings per place (8).
    pub headings: usize,
    /// A place needs this clearance from every object and wall at chassis height, m (0.45).
    pub clearance_m: f64,
    /// The detector.
    pub detector: DetectorModel,
    /// Time the robot holds still for one frame, s (0.5: settling and a frame at 30 fps).
    pub capture_s: f64,
    /// Seed of the camera noise and the detector.
    pub seed: u64,
}

impl Default for SurveySettings {
    fn default() -> Self {
        SurveySettings {
            camera: DepthCameraSpec::default(),
            stride_px: 2,
            height_m: 1.3,
            pitch_deg: 30.0,
            spacing_m: 1.0,
            headings: 8,
            clearance_m: 0.45,
            detector: DetectorModel::default(),
            capture_s: 0.5,
            seed: 1,
        }
    }
}

/// The chassis poses of a survey: lattice places clear of everything, each at
/// every heading.
pub fn survey_places(scene: &Scene, s: &SurveySettings) -> Vec<Pose2> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in &scene.floor_polygon_m {
        for a in 0..2 {
            lo[a] = lo[a].min(v[a]);
            hi[a] = hi[a].max(v[a]);
        }
    }
    let mut places = Vec::new();
    let (nx, ny) = (
        ((hi[0] - lo[0]) / s.spacing_m) as usize,
        ((hi[1] - lo[1]) / s.spacing_m) as usize,
    );
    for i in 0..=nx {
        for j in 0..=ny {
            let (x, y) = (
                lo[0] + (i as f64 + 0.5) * s.spacing_m,
                lo[1] + (j as f64 + 0.5) * s.spacing_m,
            );
            // high enough that the floor is not what is near
            let base = uvbot_core::Point3::new(x, y, s.clearance_m + 0.05);
            if !scene.is_clear_of_everything(&base, s.clearance_m) {
                continue;
            }
            for h in 0..s.headings {
                places.push(Pose2::new(
                    x,
                    y,
                    h as f64 * std::f64::consts::TAU / s.headings as f64,
                ));
            }
        }
    }
    places
}

/// The mast camera's pose on a chassis at `chassis`: above its centre at `height_m`,
/// looking ahead `pitch_deg` below the horizon.
pub fn camera_pose(s: &SurveySettings, chassis: Pose2) -> uvbot_core::Isometry3 {
    let Pose2 {
        x_m: x,
        y_m: y,
        yaw_rad: yaw,
    } = chassis;
    let pitch = s.pitch_deg.to_radians();
    let forward = Vector3::new(
        yaw.cos() * pitch.cos(),
        yaw.sin() * pitch.cos(),
        -pitch.sin(),
    );
    camera::look_at(uvbot_core::Point3::new(x, y, s.height_m), forward)
}

/// The camera poses of a survey ([`survey_places`], [`camera_pose`]).
pub fn survey_poses(scene: &Scene, s: &SurveySettings) -> Vec<uvbot_core::Isometry3> {
    survey_places(scene, s)
        .into_iter()
        .map(|c| camera_pose(s, c))
        .collect()
}

/// The simulated detector on one rendered frame: each detection with the truth's object it is
/// of (`None` for a false one).
pub fn detect(
    scene: &Scene,
    frame: &DepthFrame,
    stride: u32,
    model: &DetectorModel,
    seed: u64,
) -> Vec<(Detection, Option<usize>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = scene.objects.len();
    let mut bbox = vec![[u32::MAX, u32::MAX, 0, 0]; n];
    let mut count = vec![0usize; n];
    for (k, s) in frame.surface.iter().enumerate() {
        if let Some(Surface::Object(i)) = s {
            let (u, v) = (k as u32 % frame.width, k as u32 / frame.width);
            let b = &mut bbox[*i];
            *b = [
                b[0].min(u),
                b[1].min(v),
                b[2].max(u + stride),
                b[3].max(v + stride),
            ];
            count[*i] += (stride * stride) as usize;
        }
    }
    let (w, h) = (frame.width as f64, frame.height as f64);
    let mut out = Vec::new();
    for i in 0..n {
        if count[i] < model.min_pixels || rng.random::<f64>() >= model.p_detect {
            continue;
        }
        let [x0, y0, x1, y1] = bbox[i].map(|v| v as f64);
        let (bw, bh) = (x1 - x0, y1 - y0);
        let mut jitter = |size: f64| {
            Normal::new(0.0, model.box_noise * size).map_or(0.0, |d| d.sample(&mut rng))
        };
        let b = [
            (x0 + jitter(bw)).clamp(0.0, w),
            (y0 + jitter(bh)).clamp(0.0, h),
            (x1 + jitter(bw)).clamp(0.0, w),
            (y1 + jitter(bh)).clamp(0.0, h),
        ];
        if b[2] <= b[0] || b[3] <= b[1] {
            continue;
        }
        let o = &scene.objects[i];
        let d = Detection {
            class: o.class.clone(),
            score: rng.random_range(0.5..0.95),
            box_xyxy_px: b,
            hotspot: o.hotspot,
        };
        out.push((d, Some(i)));
    }
    if rng.random::<f64>() < model.p_false {
        let (bw, bh) = (rng.random_range(40.0..160.0), rng.random_range(40.0..160.0));
        let (x0, y0) = (
            rng.random_range(0.0..(w - bw)),
            rng.random_range(0.0..(h - bh)),
        );
        let d = Detection {
            class: "chair".into(),
            score: rng.random_range(0.25..0.5),
            box_xyxy_px: [x0, y0, x0 + bw, y0 + bh],
            hotspot: true,
        };
        out.push((d, None));
    }
    out
}

/// The survey's camera as perception's pinhole model.
pub fn camera_model(spec: &DepthCameraSpec) -> Camera {
    let (fx, fy, cx, cy) = spec.intrinsics();
    Camera {
        width: spec.width,
        height: spec.height,
        fx,
        fy,
        cx,
        cy,
        depth_scale: 1.0,
    }
}

/// A survey's perception, and how well each way of placing a detection did.
pub struct Survey {
    /// What was perceived.
    pub perception: Perception,
    /// The frames.
    pub frames: usize,
    /// Both ways of placing detections, against the truth.
    pub placement: placement::PlacementCheck,
}

/// Surveys `scene` and perceives it. The risk table is the scene's own (each class a hotspot
/// when the scene's risk says so): the simulated detector reports scene classes. Every true
/// detection is also placed the paper's way (the LiDAR's points projected into its box, through
/// the rig's camera ← laser extrinsic) and both placements are measured against the truth.
pub fn survey(
    scene: &Scene,
    s: &SurveySettings,
    p: &PerceiveSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Survey, PerceptionError> {
    let views: Vec<View> = survey_places(scene, s)
        .into_iter()
        .map(|c| {
            // a survey with localization off: belief is truth
            let truth = TruePose::new(c);
            View {
                truth,
                believed: truth.as_perfect_estimate(),
            }
        })
        .collect();
    survey_views(scene, s, p, &views, progress)
}

/// Where the chassis stood for one frame: truly (where the camera renders and
/// the laser scans from) and by the robot's estimate (what perception is told).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// The true pose.
    pub truth: TruePose,
    /// The estimate.
    pub believed: EstimatedPose,
}

/// [`survey`] from given views: each frame rendered at its true pose and perceived at the
/// believed one, so that localization error reaches the reconstruction as it would on a robot.
pub fn survey_views(
    scene: &Scene,
    s: &SurveySettings,
    p: &PerceiveSettings,
    views: &[View],
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Survey, PerceptionError> {
    let cam = camera_model(&s.camera);
    let risk = scene_risk(scene);
    let mut lidar = crate::Lidar::new(scene, uvbot_sense::LidarSpec::default(), s.seed);
    let errors = std::cell::RefCell::new(placement::PlacementCheck::default());
    let frames = views.iter().enumerate().map(|(k, view)| {
        let pose = camera_pose(s, view.believed.pose());
        let seed = s.seed ^ (k as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03);
        let f = camera::render(
            scene,
            &s.camera,
            &camera_pose(s, view.truth.pose()),
            s.stride_px,
            seed,
        );
        let found = detect(scene, &f, s.stride_px, &s.detector, seed ^ 1);
        let depth = DepthImage {
            width: f.width,
            height: f.height,
            m: f.depth_m,
        };
        let laser = placement::scan_points(&mut lidar, view.truth, view.believed);
        let at = placement::Frame {
            depth: &depth,
            camera: &cam,
            pose: &pose,
            laser: &laser,
            stride: s.stride_px,
        };
        for (d, truth_object) in &found {
            if let Some(i) = truth_object {
                errors.borrow_mut().add(&scene.objects[*i], d, &at);
            }
        }
        Ok(FrameInput {
            t: k as f64,
            image: format!("simulated frame {k}"),
            depth,
            world_from_camera: pose,
            detections: found.into_iter().map(|(d, _)| d).collect(),
        })
    });
    // perception visits the pixels the camera rendered
    let p = PerceiveSettings {
        stride_px: s.stride_px,
        ..p.clone()
    };
    let perception = perceive_frames(frames, views.len(), &cam, &risk, &p, progress)?;
    Ok(Survey {
        perception,
        frames: views.len(),
        placement: errors.into_inner().finish(),
    })
}

/// A risk table giving each of the scene's classes its hotspot flag.
fn scene_risk(scene: &Scene) -> RiskTable {
    let mut text = String::from("replace = true\n[classes]\n");
    let mut seen = std::collections::BTreeSet::new();
    for o in &scene.objects {
        if seen.insert(o.class.clone()) {
            text += &format!(
                "\"{}\" = {{ scene_class = \"{}\", hotspot = {} }}\n",
                o.class, o.class, o.hotspot
            );
        }
    }
    RiskTable::from_toml(&text).unwrap_or_default()
}

/// Distance from a point to the room's floor, ceiling or nearest wall (vertical planes over the
/// floor polygon's edges), m.
fn structure_distance(truth: &Scene, p: &Vector3<f64>) -> f64 {
    let poly = &truth.floor_polygon_m;
    let wall = (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let t = (((p.x - a[0]) * dx + (p.y - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            (p.x - a[0] - t * dx).hypot(p.y - a[1] - t * dy)
        })
        .fold(f64::INFINITY, f64::min);
    wall.min(p.z.abs()).min((truth.height_m - p.z).abs())
}

/// What was perceived against the truth.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TruthCheck {
    /// Frames of the survey.
    pub frames: usize,
    /// Median distance of a perceived hotspot cloud point to the nearest true surface (objects,
    /// walls, floor, ceiling), m.
    pub cloud_error_median_m: f64,
    /// Its 95th percentile, m.
    pub cloud_error_p95_m: f64,
    /// Share of the true hotspot surface (by area) with a perceived point within 3 cm.
    pub hotspot_area_reconstructed: f64,
    /// True hotspot objects no perceived hotspot instance stands for.
    pub missed: Vec<String>,
    /// Perceived hotspot instances that stand for no true hotspot object.
    pub invented: Vec<String>,
}

/// Compares a perception of `truth` with it. `truth_points` are the truth's surface samples.
pub fn check(
    truth: &Scene,
    truth_points: &uvbot_surface::SurfacePoints,
    p: &Perception,
    frames: usize,
) -> TruthCheck {
    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    // each object's triangles in a BVH, once
    let meshes: Vec<Option<uvbot_scene::MeshGeometry>> = truth
        .objects
        .iter()
        .map(|o| uvbot_scene::MeshGeometry::new(&o.triangles))
        .collect();
    let nearest_object = |q: &Vector3<f64>| {
        meshes
            .iter()
            .enumerate()
            .filter_map(|(i, m)| Some((i, m.as_ref()?.distance_m(&uvbot_core::Point3::from(*q)))))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((usize::MAX, f64::INFINITY))
    };
    let mut errors = Vec::new();
    let mut stands_for = Vec::new();
    let mut all = Vec::new();
    for c in &p.clouds {
        let mut votes = std::collections::BTreeMap::new();
        for q in &c.points {
            let (i, d) = nearest_object(&q.position_m);
            errors.push(d.min(structure_distance(truth, &q.position_m)));
            *votes.entry(i).or_insert(0usize) += 1;
            all.push([q.position_m.x, q.position_m.y, q.position_m.z]);
        }
        let best = votes.into_iter().max_by_key(|(_, n)| *n).map(|(i, _)| i);
        stands_for.push((
            c.instance,
            best.filter(|&i| i < truth.objects.len() && truth.objects[i].hotspot),
        ));
    }
    errors.sort_by(f64::total_cmp);
    let q = |f: f64| {
        errors
            .get(((errors.len().max(1) - 1) as f64 * f).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&all);
    let (mut total, mut covered) = (0.0, 0.0);
    for t in truth_points.points.iter().filter(|t| t.hotspot) {
        total += t.area_m2;
        let x = [t.position_m.x, t.position_m.y, t.position_m.z];
        if !all.is_empty() && tree.nearest_one::<SquaredEuclidean>(&x).distance <= 0.03 * 0.03 {
            covered += t.area_m2;
        }
    }
    let missed = truth
        .objects
        .iter()
        .enumerate()
        .filter(|(i, o)| o.hotspot && o.target && !stands_for.iter().any(|s| s.1 == Some(*i)))
        .map(|(_, o)| o.id.clone())
        .collect();
    let invented = stands_for
        .iter()
        .filter(|s| s.1.is_none())
        .map(|s| {
            let i = &p.instances[s.0 - 1];
            format!("{}-{}", i.class, i.id)
        })
        .collect();
    TruthCheck {
        frames,
        cloud_error_median_m: q(0.5),
        cloud_error_p95_m: q(0.95),
        hotspot_area_reconstructed: if total > 0.0 { covered / total } else { 0.0 },
        missed,
        invented,
    }
}
