//! The arm at the true pose, judged from outside the planner: at every stop
//! the robot reached, the arm's links (the kinematics' capsules) at every
//! checkpoint of every segment it sweeps there, and along its moves from one
//! segment to the next, placed where the true chassis stands, against the
//! true room's triangles, walls, floor and ceiling (`uvbot-sim`'s [`Body`]).
//! The planner cleared them at the planned pose, against the scene's shapes
//! and with its clearance; the localization error moves them all.

use rayon::prelude::*;
use serde::Serialize;
use std::cell::RefCell;
use uvbot_core::Pose2;
use uvbot_scene::Scene;
use uvbot_sim::{Body, Touch};

/// The arm's contacts with the true room.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ArmAtTruth {
    /// Arm configurations checked (segment checkpoints and move steps).
    pub checks: usize,
    /// Of them, those at which a link or the head met the true room.
    pub contacts: usize,
    /// What was met (object ids, `wall`, `floor`, `ceiling`), each once, in
    /// the order of the stops.
    pub touched: Vec<String>,
}

/// Checks one stop's configurations, in order.
struct StopCheck<'a> {
    body: &'a Body,
    kinematics: &'a uvbot_arm::Arm,
    world_from_base: uvbot_core::Isometry3,
    checks: usize,
    contacts: usize,
    touched: Vec<Touch>,
}

impl StopCheck<'_> {
    fn check(&mut self, q: &[f64; 6]) {
        self.checks += 1;
        let Ok(links) = self.kinematics.chain.link_capsules(q) else {
            return;
        };
        let first = links.iter().find_map(|c| {
            let (a, b) = (self.world_from_base * c.a, self.world_from_base * c.b);
            self.body.capsule_touches(a, b, c.radius_m)
        });
        if let Some(t) = first {
            self.contacts += 1;
            if !self.touched.contains(&t) {
                self.touched.push(t);
            }
        }
    }

    /// The joint-space move from `a` to `b` at the planner's own check step
    /// (its end included, its start not).
    fn check_move(&mut self, a: &[f64; 6], b: &[f64; 6]) {
        let steps = RefCell::new(Vec::new());
        self.kinematics.moves_clear(a, b, &|q| {
            steps.borrow_mut().push(*q);
            true
        });
        for q in steps.into_inner() {
            self.check(&q);
        }
    }
}

/// The arm of `plan` at the true stop poses `truth` (`None`: not reached;
/// nothing is swept there) in the true room `scene`.
pub(super) fn arm_at_truth(
    scene: &Scene,
    plan: &uvbot_plan::Plan,
    kinematics: &uvbot_arm::Arm,
    truth: &[Option<Pose2>],
) -> ArmAtTruth {
    let body = Body::new(scene);
    let segments = &plan.arm.segments;
    let per_stop: Vec<StopCheck> = truth
        .par_iter()
        .enumerate()
        .filter_map(|(k, pose)| {
            let mut c = StopCheck {
                body: &body,
                kinematics,
                world_from_base: kinematics.world_from_base(pose.as_ref()?),
                checks: 0,
                contacts: 0,
                touched: Vec::new(),
            };
            let mut last: Option<[f64; 6]> = None;
            for seg in segments.iter().filter(|s| s.stop == k) {
                if let Some(from) = last {
                    let mut at = from;
                    for q in seg.joints.approach.iter().chain([&seg.joints.q_start()]) {
                        c.check_move(&at, q);
                        at = *q;
                    }
                }
                for q in &seg.joints.q {
                    c.check(q);
                }
                last = Some(seg.joints.q_end());
            }
            Some(c)
        })
        .collect();
    let mut out = ArmAtTruth::default();
    let mut touched: Vec<Touch> = Vec::new();
    for c in per_stop {
        out.checks += c.checks;
        out.contacts += c.contacts;
        for t in c.touched {
            if !touched.contains(&t) {
                touched.push(t);
            }
        }
    }
    out.touched = touched
        .into_iter()
        .map(|t| body.name(t).to_string())
        .collect();
    out
}
