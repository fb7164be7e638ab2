//! What a mission gives: its legs, times, energy, coverage, cards and
//! verdicts, as the report and `compare.json` show them.

use super::*;

/// One driven leg, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct LegSummary {
    /// Tour node it starts from (0 the start pose).
    pub from: usize,
    /// Tour node it ends at.
    pub to: usize,
    /// The pose it drives to, `[x, y, yaw]`.
    #[serde(serialize_with = "uvbot_core::pose_as_array")]
    pub goal: Pose2,
    /// Outcome (of the last attempt).
    pub status: LegStatus,
    /// Times it was driven ([`LEG_ATTEMPTS`] at most).
    pub attempts: usize,
    /// Whether, having failed, the robot drove back along its track to
    /// where the leg began (its time is in `time_s`).
    pub retraced: bool,
    /// Simulated time, all attempts, s.
    pub time_s: f64,
    /// A* path length (of the last attempt), m.
    pub path_length_m: f64,
    /// Final position error, m.
    pub final_error_m: f64,
    /// Final heading error, rad.
    pub final_error_rad: f64,
    /// The driven poses (backing out of the last stop, the attempts, any
    /// retrace), every [`MissionSettings::trajectory_every`]-th control
    /// step, starting where the last leg ended. With localization these
    /// are belief: the poses the controller drove its estimate along.
    #[serde(serialize_with = "uvbot_core::poses_as_arrays")]
    pub trajectory: Vec<Pose2>,
    /// Where the robot came to rest, `[x, y, yaw]`.
    #[serde(serialize_with = "uvbot_core::pose_as_array")]
    pub end: Pose2,
}

/// Coverage on cards and surface points.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Coverage {
    /// Hotspot cards at or above the evaluation dose (25 mJ/cm²).
    pub hotspot_cards_ok: usize,
    /// Hotspot cards.
    pub hotspot_cards: usize,
    /// Cards at or above the other target (5 mJ/cm²).
    pub cards_ok: usize,
    /// Cards.
    pub cards: usize,
    /// Hotspot surface area at or above 25 mJ/cm², share.
    pub hotspot_area_share: f64,
    /// Target surface area at or above 5 mJ/cm², share.
    pub area_share: f64,
}

impl Coverage {
    /// The cards' part, as the scorer counts it.
    pub fn card_coverage(&self) -> uvbot_sim::CardCoverage {
        uvbot_sim::CardCoverage {
            hotspot_cards_ok: self.hotspot_cards_ok,
            hotspot_cards: self.hotspot_cards,
            cards_ok: self.cards_ok,
            cards: self.cards,
        }
    }
    /// HCR, %.
    pub fn hcr_percent(&self) -> f64 {
        self.card_coverage().hcr_percent()
    }
    /// OCR, %.
    pub fn ocr_percent(&self) -> f64 {
        self.card_coverage().ocr_percent()
    }
}

/// One object's surface after a mission: how much reached its target.
#[derive(Debug, Clone, Serialize)]
pub struct ObjectVerdict {
    /// The object.
    pub object: String,
    /// Whether it is a hotspot.
    pub hotspot: bool,
    /// Its sampled points.
    pub points: usize,
    /// Points below their target.
    pub points_short: usize,
    /// Share of its area at or above its target (22 mJ/cm² on hotspots,
    /// else 5).
    pub share_at_target: f64,
}

impl ObjectVerdict {
    /// `dosed to target`, `partly dosed` or `not dosed`.
    pub fn verdict(&self) -> &'static str {
        if self.points_short == 0 {
            "dosed to target"
        } else if self.share_at_target > 0.0 {
            "partly dosed"
        } else {
            "not dosed"
        }
    }
}

/// One robot's mission (written to `compare.json` as a
/// [`crate::record::MissionRecord`]).
#[derive(Debug, Clone)]
pub struct Mission {
    /// Which robot.
    pub robot: RobotKind,
    /// The start pose (by the door).
    pub start: Pose2,
    /// Stops in visiting order.
    pub stops: Vec<Pose2>,
    /// Lamps-on time at each stop, in visiting order, s.
    pub stop_uv_s: Vec<f64>,
    /// Whether the order is provably optimal.
    pub tour_exact: bool,
    /// Stops the robot never reached within tolerance (after its retries):
    /// nothing is disinfected there.
    pub missed_stops: usize,
    /// The legs, start → stops → start.
    pub legs: Vec<LegSummary>,
    /// Where ET goes: arm sweeping, lamps alone, driving, arm transit,
    /// interlock pauses.
    pub time: TimeBreakdown,
    /// Each lamp group's light emitted, against what the targets need.
    pub energy: Energy,
    /// UV time per object (arm segments), s.
    pub object_time_s: Vec<(String, f64)>,
    /// Dose of each card, J/m².
    pub card_dose_j_per_m2: Vec<f64>,
    /// Coverage.
    pub coverage: Coverage,
    /// Per target object, its share at target.
    pub objects: Vec<ObjectVerdict>,
    /// How its UV times were set: its plan's LP, or fixed (the Towerbot).
    pub status: MissionStatus,
    /// Points the arm's segments and stops cannot dose to target.
    pub unreachable_points: usize,
    /// Points the arm's segments and stops cannot dose to target, per object id (objects with any).
    pub unreachable_by_object: Vec<(String, usize)>,
    /// Points the plan leaves short at the surface price (soft targets), per
    /// object id (objects with any).
    pub short_by_object: Vec<(String, usize)>,
    /// What the arm's sweep leaves out, per object: `(object id, reason,
    /// segments)`.
    pub unswept: Vec<(String, String, usize)>,
    /// Hotspot objects the base cannot get to, with why.
    pub inaccessible_hotspots: Vec<(String, Access)>,
    /// Sampled points.
    pub points: usize,
    /// Each card below its threshold (25 mJ/cm² on hotspots, else 5), and why.
    pub card_notes: Vec<CardNote>,
    /// With localization simulated: its errors, the cards at the true
    /// poses, the dose margin and its cost.
    pub truth: Option<TruthOutcome>,
    /// With localization simulated and people in the scene: the interlock's
    /// account (one entry per person). Its pauses are in ET.
    pub safety: Option<Safety>,
    /// The surface points and the dose each got (as planned, at the stops
    /// reached), for the dose cloud; not in the JSON.
    pub dose_cloud: Option<DoseCloud>,
}

impl Mission {
    /// Lamps on, s.
    pub fn uv_time_s(&self) -> f64 {
        self.time.uv_s()
    }
    /// Driving, s.
    pub fn drive_time_s(&self) -> f64 {
        self.time.driving_s
    }
    /// Arm moves between segments, s.
    pub fn arm_transit_s(&self) -> f64 {
        self.time.arm_transit_s
    }
    /// ET, s.
    pub fn execution_time_s(&self) -> f64 {
        self.time.execution_time_s()
    }
}

/// How a mission's UV times were set.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionStatus {
    /// By its plan's LP, which ended so.
    Planned(uvbot_optimize::DwellStatus),
    /// A fixed time at each stop of a fixed path (the Towerbot).
    Fixed,
}

impl MissionStatus {
    /// The name files and reports give it: the LP's status (`Optimal`,
    /// `Infeasible`, `SolverFailed(…)`) or `fixed`.
    pub fn name(&self) -> String {
        match self {
            MissionStatus::Planned(s) => format!("{s:?}"),
            MissionStatus::Fixed => "fixed".into(),
        }
    }
}

impl Serialize for MissionStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

/// Where a mission's ET goes, s; the parts sum to ET.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct TimeBreakdown {
    /// The arm sweeping its segments, head lamps on (the back lamps burn too).
    pub arm_sweeping_s: f64,
    /// Lamps on at a stop with the arm not sweeping: the back lamps (or the
    /// Towerbot's tower) alone.
    pub lamps_alone_s: f64,
    /// Driving between stops.
    pub driving_s: f64,
    /// The arm moving between segments, lamps off.
    pub arm_transit_s: f64,
    /// Lamps off for people in the room (the interlock).
    pub paused_s: f64,
    /// The plan's lamps-on and arm-transit time never spent: the stops
    /// after the interlock ended the round (someone stayed). Subtracted.
    pub skipped_s: f64,
}

impl TimeBreakdown {
    /// Lamps-on time: the arm sweeping and the lamps alone, s.
    pub fn uv_s(&self) -> f64 {
        self.arm_sweeping_s + self.lamps_alone_s
    }

    /// Execution time ET: lamps on, driving, arm transit and the
    /// interlock's pauses, less what a round ended early never spent, s.
    pub fn execution_time_s(&self) -> f64 {
        self.uv_s() + self.driving_s + self.arm_transit_s + self.paused_s - self.skipped_s
    }
}

/// The UV-C energy each lamp group emits on a mission, against the energy
/// its targets need: Σ over surface points of area × target (hotspots
/// 22 mJ/cm², others 5). `needed / emitted` is how well the light is used.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Energy {
    /// `(group, tubes, W per tube, hours on, J emitted)`: `head`, `back`,
    /// `tower`.
    pub groups: Vec<LampGroup>,
    /// Σ area × target over the sampled points, J.
    pub needed_j: f64,
}

/// One lamp group's light.
#[derive(Debug, Clone, Serialize)]
pub struct LampGroup {
    /// `head`, `back` or `tower`.
    pub group: String,
    /// Tubes in it.
    pub tubes: usize,
    /// UV-C flux of one tube, W.
    pub flux_per_tube_w: f64,
    /// Time on, s.
    pub on_s: f64,
    /// Energy emitted, J.
    pub emitted_j: f64,
}

impl LampGroup {
    /// `head 3 × 0.9 W for 1 h 23 min: 13 kJ`.
    pub fn describe(&self) -> String {
        format!(
            "{} {} × {:.1} W for {}: {:.0} kJ",
            self.group,
            self.tubes,
            self.flux_per_tube_w,
            uvbot_core::format_duration(self.on_s),
            self.emitted_j / 1e3
        )
    }
}

impl Energy {
    /// Energy emitted by every group, J.
    pub fn emitted_j(&self) -> f64 {
        self.groups.iter().map(|g| g.emitted_j).sum()
    }
    /// `needed / emitted`: the share of the light the targets need.
    pub fn efficiency(&self) -> f64 {
        let e = self.emitted_j();
        if e > 0.0 {
            self.needed_j / e
        } else {
            0.0
        }
    }
}

/// A lamp group on for `on_s`.
pub(crate) fn lamp_group(group: &str, tubes: usize, flux_w: f64, on_s: f64) -> LampGroup {
    LampGroup {
        group: group.into(),
        tubes,
        flux_per_tube_w: flux_w,
        on_s,
        emitted_j: tubes as f64 * flux_w * on_s,
    }
}

/// Σ area × target of the points, J.
pub(crate) fn energy_needed_j(points: &uvbot_surface::SurfacePoints) -> f64 {
    points
        .points
        .iter()
        .map(|p| p.area_m2 * p.target_j_per_m2)
        .sum()
}

/// Every surface point of a mission and its dose.
#[derive(Debug, Clone)]
pub struct DoseCloud {
    /// The points.
    pub points: uvbot_surface::SurfacePoints,
    /// Dose of each, J/m².
    pub dose_j_per_m2: Vec<f64>,
    /// Points no column can bring to target.
    pub unreachable: Vec<bool>,
}

/// A card below its threshold.
#[derive(Debug, Clone, Serialize)]
pub struct CardNote {
    /// Card id.
    pub card: String,
    /// Object id.
    pub object: String,
    /// Its dose, mJ/cm².
    pub dose_mj_per_cm2: f64,
    /// Its threshold, mJ/cm².
    pub threshold_mj_per_cm2: f64,
    /// Why.
    pub why: CardWhy,
}

/// Why a card is below its threshold.
#[derive(Debug, Clone, Serialize)]
pub enum CardWhy {
    /// The robot runs a fixed path and time, not a plan (Towerbot).
    FixedTime,
    /// The plan doses it, but the robot did not get to some of its stops
    /// (driving failed after its retries), so it was not.
    StopsMissed {
        /// Stops missed in the mission.
        missed: usize,
    },
    /// The surface under the card is left short on purpose: with soft
    /// targets, meeting it costs more than the surface price.
    LeftShort,
    /// The surface under the card is one the arm's stops cannot dose to its target:
    /// the arm's sweep of the object leaves it out (the object's unswept
    /// segments by reason, e.g. `12 too low`) and the lamps elsewhere do
    /// not make up for it.
    NotReached {
        /// The object's unswept segments, by reason.
        unswept: String,
    },
    /// Dosed to its planning target, which is below the card threshold
    /// (hotspots are planned to 22 mJ/cm² and judged at 25, as in the paper).
    PlannedBelowThreshold {
        /// The planning target, mJ/cm².
        target_mj_per_cm2: f64,
    },
    /// Below its planning target: the card lies between sampled points
    /// (the nearest one is this far away).
    BetweenSamples {
        /// m.
        nearest_point_m: f64,
    },
}

impl Mission {
    /// Legs that ended at their goal.
    pub fn legs_reached(&self) -> usize {
        self.legs
            .iter()
            .filter(|l| l.status == LegStatus::Reached)
            .count()
    }

    /// Hotspot surface no stop of its plan can bring to target, m² (of
    /// the sampled points; 0 for a robot without a dose cloud).
    pub fn unreachable_hotspot_area_m2(&self) -> f64 {
        self.dose_cloud.as_ref().map_or(0.0, |c| {
            c.points
                .points
                .iter()
                .zip(&c.unreachable)
                .filter(|(p, u)| p.hotspot && **u)
                .map(|(p, _)| p.area_m2)
                .sum::<f64>()
                + 0.0 // an empty sum is -0.0
        })
    }
}
