//! Turning on the spot: where to back out to, and the straight line exit
//! of a tight pose. Whether a pose can be turned on is the footprint's
//! exact answer ([`uvbot_map::Footprint::turnable`]), passed in.

use uvbot_core::Pose2;

/// Where to back out to from the end of a driven trajectory: the pose
/// nearest its end (a few steps further back, for a margin, where they are
/// also turnable) at which the chassis can turn on the spot; its start if
/// none is. Driving the trajectory backwards to it is collision-free.
pub fn backout_index(trajectory: &[Pose2], turnable: &dyn Fn(&Pose2) -> bool) -> usize {
    const MARGIN_STEPS: usize = 5;
    let Some(last) = (0..trajectory.len())
        .rev()
        .find(|&i| turnable(&trajectory[i]))
    else {
        return 0;
    };
    let mut best = last;
    for i in (last.saturating_sub(MARGIN_STEPS)..last).rev() {
        if !turnable(&trajectory[i]) {
            break;
        }
        best = i;
    }
    best
}

/// The nearest pose on `pose`'s heading line (up to 3 m ahead or behind,
/// same heading) where the chassis can turn on the spot and that is
/// reached from `pose` by a straight, collision-free move; `pose` itself
/// if it is turnable. Tight stops are approached and left through it.
pub fn line_exit(
    pose: &Pose2,
    collides: &dyn Fn(&Pose2) -> bool,
    turnable: &dyn Fn(&Pose2) -> bool,
) -> Option<Pose2> {
    if turnable(pose) {
        return Some(*pose);
    }
    let (c, sn) = (pose.yaw_rad.cos(), pose.yaw_rad.sin());
    let on_line = |d: f64| Pose2::new(pose.x_m + d * c, pose.y_m + d * sn, pose.yaw_rad);
    const STEP_M: f64 = 0.025;
    const MARGIN_STEPS: usize = 6;
    let mut open = [true, true];
    for k in 1..=120 {
        for (side, sign) in [-1.0f64, 1.0].into_iter().enumerate() {
            if !open[side] {
                continue;
            }
            let p = on_line(sign * STEP_M * k as f64);
            if collides(&p) {
                open[side] = false;
            } else if turnable(&p) {
                // the first turnable pose is at the edge of turnability:
                // go on for a margin where the line allows
                let mut best = p;
                for q in 1..=MARGIN_STEPS {
                    let r = on_line(sign * STEP_M * (k + q) as f64);
                    if collides(&r) || !turnable(&r) {
                        break;
                    }
                    best = r;
                }
                return Some(best);
            }
        }
        if !open[0] && !open[1] {
            return None;
        }
    }
    None
}
