//! The robot's and the dose standards' fields checked into SI, and the
//! work a scene asks for bounded before anything is sampled or swept.

use uvbot_core::{dose_j_per_m2, Vector3};

use crate::locate::FieldPath;
use crate::parse::Checker;
use crate::scene::{Lamp, Object, Robot, Shape, Standards};
use crate::SceneError;

pub(crate) fn robot(
    c: &Checker,
    r: &crate::format::RobotFile,
    room_height_m: f64,
) -> Result<Robot, SceneError> {
    let rp = || FieldPath::default().key("robot");
    let chassis_size_m = {
        let mut s = Vector3::zeros();
        for (k, max) in [2.0, 2.0, 2.0].into_iter().enumerate() {
            s[k] = c.positive_upto(
                rp().key("chassis_size_m").index(k),
                r.chassis_size_m[k],
                max,
            )?;
        }
        s
    };
    let back_lamp = c.lamp(rp().key("back_lamp"), &r.back_lamp)?;
    let back_lamp_height_m = back_lamp_height(c, r, &back_lamp, room_height_m)?;
    let arm_mount_forward_m = {
        let v = c.finite(rp().key("arm_mount_forward_m"), r.arm_mount_forward_m)?;
        // the arm's base (TM5-700 flange Ø 0.19 m) stands on the chassis top
        let half = 0.5 * chassis_size_m.x - 0.095;
        if v.abs() > half {
            return Err(c.invalid(
                rp().key("arm_mount_forward_m"),
                &format!("a mount on the chassis top, within ±{half:.3} m of its centre"),
                v,
            ));
        }
        v
    };
    if r.back_lamp_count > 8 {
        return Err(c.invalid(
            rp().key("back_lamp_count"),
            "an integer in 0..=8",
            r.back_lamp_count,
        ));
    }
    Ok(Robot {
        head_lamp: c.lamp(rp().key("head_lamp"), &r.head_lamp)?,
        head_spacing_m: c.positive_upto(rp().key("head_spacing_m"), r.head_spacing_m, 0.5)?,
        back_lamp,
        back_lamp_count: r.back_lamp_count,
        standoff_m: c.within(rp().key("standoff_m"), r.standoff_m, 0.05, true, 1.0)?,
        max_head_speed_m_per_s: c.positive_upto(
            rp().key("max_head_speed_m_per_s"),
            r.max_head_speed_m_per_s,
            2.0,
        )?,
        chassis_size_m,
        arm_mount_forward_m,
        back_lamp_height_m,
        back_lamp_rear_inset_m: c.within(
            rp().key("back_lamp_rear_inset_m"),
            r.back_lamp_rear_inset_m,
            0.0,
            true,
            0.5 * chassis_size_m.x,
        )?,
        back_lamp_side_inset_m: c.within(
            rp().key("back_lamp_side_inset_m"),
            r.back_lamp_side_inset_m,
            0.0,
            true,
            0.5 * chassis_size_m.y,
        )?,
        row_spacing_m: c.within(rp().key("row_spacing_m"), r.row_spacing_m, 0.01, true, 1.0)?,
        segment_length_m: c.within(
            rp().key("segment_length_m"),
            r.segment_length_m,
            0.01,
            true,
            1.0,
        )?,
        clearance_m: c.within(rp().key("clearance_m"), r.clearance_m, 0.0, true, 0.5)?,
    })
}

/// The back tubes' centre height, m: their whole length between the floor
/// and the ceiling (when there are back tubes).
fn back_lamp_height(
    c: &Checker,
    r: &crate::format::RobotFile,
    back_lamp: &Lamp,
    room_height_m: f64,
) -> Result<f64, SceneError> {
    let rp = || FieldPath::default().key("robot");
    let back_lamp_height_m =
        c.positive_upto(rp().key("back_lamp_height_m"), r.back_lamp_height_m, 20.0)?;
    if r.back_lamp_count > 0 {
        let (lo, hi) = (
            back_lamp_height_m - 0.5 * back_lamp.length_m,
            back_lamp_height_m + 0.5 * back_lamp.length_m,
        );
        if lo < 0.0 || hi > room_height_m {
            return Err(c.invalid(
                rp().key("back_lamp_height_m"),
                &format!(
                    "back tubes ({} m long) between the floor and the ceiling at {room_height_m} m",
                    back_lamp.length_m
                ),
                format!("{back_lamp_height_m} (the tubes span {lo:.3} to {hi:.3} m)"),
            ));
        }
    }
    Ok(back_lamp_height_m)
}

/// Largest dose target or threshold, mJ/cm² (200× the paper's 25).
pub const MAX_DOSE_MJ_PER_CM2: f64 = 5000.0;

pub(crate) fn standards(c: &Checker, d: &crate::format::DoseFile) -> Result<Standards, SceneError> {
    let dp = || FieldPath::default().key("dose");
    let dose = |key: &str, v: f64| -> Result<f64, SceneError> {
        c.positive_upto(dp().key(key), v, MAX_DOSE_MJ_PER_CM2)
    };
    let hot = dose("hotspot_target_mj_per_cm2", d.hotspot_target_mj_per_cm2)?;
    let other = dose("other_target_mj_per_cm2", d.other_target_mj_per_cm2)?;
    let hcr = dose("hcr_threshold_mj_per_cm2", d.hcr_threshold_mj_per_cm2)?;
    let ocr = dose("ocr_threshold_mj_per_cm2", d.ocr_threshold_mj_per_cm2)?;
    if hot < other {
        return Err(c.invalid(
            dp().key("hotspot_target_mj_per_cm2"),
            &format!("a hotspot target ≥ other_target_mj_per_cm2 ({other})"),
            hot,
        ));
    }
    if hcr < ocr {
        return Err(c.invalid(
            dp().key("hcr_threshold_mj_per_cm2"),
            &format!("an HCR threshold ≥ ocr_threshold_mj_per_cm2 ({ocr})"),
            hcr,
        ));
    }
    let min_seg = c.within(
        dp().key("min_segment_dwell_s"),
        d.min_segment_dwell_s,
        0.0,
        true,
        60.0,
    )?;
    let max_seg = c.within(
        dp().key("max_segment_dwell_s"),
        d.max_segment_dwell_s,
        0.0,
        false,
        3600.0,
    )?;
    if max_seg < min_seg {
        return Err(c.invalid(
            dp().key("max_segment_dwell_s"),
            &format!("a number ≥ min_segment_dwell_s ({min_seg})"),
            max_seg,
        ));
    }
    Ok(Standards {
        hotspot_target_j_per_m2: dose_j_per_m2(hot),
        other_target_j_per_m2: dose_j_per_m2(other),
        hcr_threshold_j_per_m2: dose_j_per_m2(hcr),
        ocr_threshold_j_per_m2: dose_j_per_m2(ocr),
        min_segment_dwell_s: min_seg,
        max_segment_dwell_s: max_seg,
        max_stop_dwell_s: c.within(
            dp().key("max_stop_dwell_s"),
            d.max_stop_dwell_s,
            0.0,
            true,
            36000.0,
        )?,
    })
}

/// The surface points and sweep segments the scene asks for, estimated
/// before anything is sampled or swept, within
/// [`crate::checks::MAX_SURFACE_POINTS`] and [`crate::checks::MAX_SWEEP_SEGMENTS`].
pub(crate) fn bounded_work(
    c: &Checker,
    objects: &[Object],
    robot: &Robot,
    points_per_m2: f64,
) -> Result<(), SceneError> {
    use crate::checks::{estimated_segments, MAX_SURFACE_POINTS, MAX_SWEEP_SEGMENTS};
    let geometry_field = |i: usize| {
        let g = FieldPath::default().key("objects").index(i).key("geometry");
        match objects[i].shape {
            Shape::Box { .. } => g.key("size_m"),
            Shape::Cylinder { .. } => g,
            Shape::Mesh { .. } => g.key("scale"),
            Shape::Cloud { .. } => g.key("file"),
        }
    };
    let (mut points, mut segments) = (0.0, 0.0);
    for (i, o) in objects.iter().enumerate().filter(|(_, o)| o.target) {
        let p = o.area_m2() * points_per_m2;
        if p > MAX_SURFACE_POINTS {
            return Err(c.invalid(
                geometry_field(i),
                &format!("an object of at most {MAX_SURFACE_POINTS:.0e} surface points"),
                format!("`{}`: {p:.2e} surface points at {points_per_m2}/m²", o.id),
            ));
        }
        let s = estimated_segments(o, robot.row_spacing_m, robot.segment_length_m);
        if s > MAX_SWEEP_SEGMENTS {
            return Err(c.invalid(
                geometry_field(i),
                &format!("an object of at most {MAX_SWEEP_SEGMENTS:.0e} sweep segments"),
                format!(
                    "`{}`: about {s:.2e} segments at row_spacing_m = {} and segment_length_m = {}",
                    o.id, robot.row_spacing_m, robot.segment_length_m
                ),
            ));
        }
        points += p;
        segments += s;
    }
    if points > MAX_SURFACE_POINTS {
        return Err(c.invalid(
            FieldPath::default().key("sampling").key("points_per_m2"),
            &format!("a density giving at most {MAX_SURFACE_POINTS:.0e} surface points"),
            format!("{points_per_m2}: {points:.2e} points over all objects"),
        ));
    }
    if segments > MAX_SWEEP_SEGMENTS {
        return Err(c.invalid(
            FieldPath::default().key("robot").key("row_spacing_m"),
            &format!(
                "a row spacing and segment length giving at most {MAX_SWEEP_SEGMENTS:.0e} sweep segments"
            ),
            format!(
                "{} (segment_length_m {}): about {segments:.2e} segments over all objects",
                robot.row_spacing_m, robot.segment_length_m
            ),
        ));
    }
    Ok(())
}
