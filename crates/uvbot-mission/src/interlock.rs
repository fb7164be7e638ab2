//! The UV interlock: while the lamps burn at a stop, the robot watches its
//! own LiDAR scans for people ([`PersonDetector`]: never the scene's
//! truth); on a person every lamp goes off at that control tick; the lamps
//! come back on once the room has looked clear for `resume_after_s`, and
//! the stop's schedule goes on from where it stopped.
//!
//! **Lost from view is not gone.** A person the robot last saw farther
//! than `exit_radius_m` from every exit (the scene's `door` objects, else
//! the mission's start, which is beside the door) may only have walked
//! behind furniture: they are presumed in the room, and the lamps stay off
//! (at this stop and the next) until they are seen again and lost at an
//! exit, or the wait passes `max_wait_s` and the stop's rest is given up.
//! (One person at a time: a second one leaving clears the presumption.)
//!
//! **The make-up dose.** Resuming the schedule delivers exactly the dwell
//! the plan wanted, so every dose (and HCR) is the plan's; only ET grows
//! by the pause. Re-solving the rest of the LP with the dose delivered so
//! far as an offset gives the same rest: were there a cheaper rest, the
//! dose so far plus it would beat the plan's optimum (the premise's
//! re-solve is this, in closed form). What not making it up would cost is
//! reported too (the stop's remaining dwell dropped).
//!
//! **Exposure** (truth, for the report): at every tick with lamps on, the
//! irradiance of each lit tube at each person's eyes and skin (eye height
//! and 1.1 m, the forearm), each tube taken face-on (the worst a person can
//! turn), seen through the room (three points along the tube, the visible
//! share), summed over time; compared with the ACGIH / ICNIRP limit for
//! 254 nm, 6 mJ/cm² in 8 h.
//!
//! A scene without people is not watched tick by tick (its callers do not
//! call it: nothing could be found, no alarm in 3 000 empty-room scans,
//! `uvbot-localize`'s tests).

use uvbot_core::LineOfSight;
use uvbot_localize::{DetectorSettings, PersonDetector};
use uvbot_sense::LidarSpec;
use uvbot_sim::{legs, Lidar};

use super::drive::Parked;
use super::*;

/// ACGIH TLV / ICNIRP limit at 254 nm: 6 mJ/cm² per 8 h, in J/m².
pub const EXPOSURE_LIMIT_J_PER_M2: f64 = 60.0;

/// How the interlock acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterlockSettings {
    /// The room must look clear this long before the lamps go back on, s.
    /// Default 30.
    pub resume_after_s: f64,
    /// The watch's tick (the control rate), s. Default 0.1.
    pub tick_s: f64,
    /// The person detector.
    pub detector: DetectorSettings,
    /// Skin point height, m. Default 1.1.
    pub skin_height_m: f64,
    /// The longest wait for the room to clear at one stop, s; past it the
    /// stop's remaining dose is given up (and reported). Default 3600.
    pub max_wait_s: f64,
    /// A person lost from view nearer than this to an exit has left; one
    /// lost farther in is presumed still in the room, m. Default 0.5 (about
    /// a stride: a person walking out is last seen in the doorway).
    pub exit_radius_m: f64,
}

impl Default for InterlockSettings {
    fn default() -> Self {
        InterlockSettings {
            resume_after_s: 30.0,
            tick_s: 0.1,
            detector: DetectorSettings::default(),
            skin_height_m: 1.1,
            max_wait_s: 3600.0,
            exit_radius_m: 0.5,
        }
    }
}

/// One person's encounter with one robot.
#[derive(Debug, Clone, Serialize)]
pub struct PersonSafety {
    /// The person.
    pub person: String,
    /// Walked in, mission time, s.
    pub entered_s: f64,
    /// Walked out, s.
    pub left_s: f64,
    /// The robot's first confirmed detection while the person was in the
    /// room, s (`None`: never seen, e.g. only while it drove with lamps off).
    pub detected_s: Option<f64>,
    /// When the lamps went off for them, s (`None`: they were not on).
    pub lamps_off_s: Option<f64>,
    /// When the lamps came back on, s.
    pub resumed_s: Option<f64>,
    /// UV-C at the eyes, mJ/cm².
    pub eye_exposure_mj_per_cm2: f64,
    /// … on the skin point, mJ/cm².
    pub skin_exposure_mj_per_cm2: f64,
    /// The larger, mJ/cm².
    pub exposure_mj_per_cm2: f64,
    /// The limit, 6 mJ/cm² per 8 h.
    pub limit_mj_per_cm2: f64,
}

/// The interlock's account of a mission.
#[derive(Debug, Clone, Serialize)]
pub struct Safety {
    /// One entry per person in the scene.
    pub people: Vec<PersonSafety>,
    /// Lamps-off intervals `[off, on]`, mission time, s.
    pub pauses: Vec<[f64; 2]>,
    /// Time the interlock added to ET, s.
    pub paused_s: f64,
    /// Detections with nobody in the room.
    pub false_alarms: usize,
    /// Stops whose room never cleared within `max_wait_s`: the rest of
    /// their dose was given up (the `truth` card figures assume it
    /// delivered; the figures without make-up below do not).
    pub stops_given_up: usize,
    /// HCR / OCR had the interrupted stops not been made up (their
    /// remaining dwell dropped), %.
    pub hcr_without_makeup_percent: f64,
    /// … OCR, %.
    pub ocr_without_makeup_percent: f64,
}

/// What burns at one stop, in the order the plan burns it (true poses).
pub(super) struct StopLamps {
    /// Back lamps for the whole stop (or a tower), with its column.
    pub(super) back: Option<(usize, Emitter)>,
    /// The arm's segments in order: column, emitter, dwell (s).
    pub(super) arm: Vec<(usize, Emitter, f64)>,
    /// Lamps-on time, s.
    pub(super) uv_s: f64,
    /// Lamps-off time after it (arm transit), s.
    pub(super) after_s: f64,
}

impl StopLamps {
    /// The tubes burning `tau` seconds into the stop.
    fn lit(&self, tau: f64) -> Vec<Tube> {
        let mut out = self
            .back
            .as_ref()
            .map(|(_, e)| e.tubes_at(0.0))
            .unwrap_or_default();
        let mut start = 0.0;
        for (_, e, d) in &self.arm {
            if tau < start + d {
                out.extend(e.tubes_at(((tau - start) / d.max(1e-9)).clamp(0.0, 1.0)));
                break;
            }
            start += d;
        }
        out
    }

    /// Columns and the share of their dwell delivered by `tau`.
    fn delivered(&self, tau: f64) -> Vec<(usize, f64)> {
        let mut out: Vec<(usize, f64)> = self
            .back
            .iter()
            .map(|(c, _)| (*c, (tau / self.uv_s.max(1e-9)).min(1.0)))
            .collect();
        let mut start = 0.0;
        for (c, _, d) in &self.arm {
            out.push((*c, ((tau - start) / d.max(1e-9)).clamp(0.0, 1.0)));
            start += d;
        }
        out
    }
}

/// Irradiance at `p` of `tubes`, each face-on and seen through the room
/// (the visible share of three points along it), W/m².
fn irradiance_at(scene: &Scene, p: Point3, tubes: &[Tube]) -> f64 {
    tubes
        .iter()
        .map(|t| {
            let to = t.center_m - p;
            let Some(n) = uvbot_core::UnitVector3::try_new(to, 1e-9) else {
                return 0.0;
            };
            let h = 0.5 * t.length_m;
            let seen = [-h, 0.0, h]
                .iter()
                .filter(|&&l| scene.is_clear(&p, &(t.center_m + t.axis.into_inner() * l)))
                .count();
            t.irradiance_exact(&p, &n) * seen as f64 / 3.0
        })
        .sum()
}

/// One stop watched tick by tick: returns the time it took (lamps on +
/// pauses) and the lamps-on fraction delivered before the first pause.
#[allow(clippy::too_many_arguments)]
fn watch_stop(
    scene: &Scene,
    lamps: &StopLamps,
    at: &Parked,
    lidar: &mut Lidar,
    detector: &mut PersonDetector,
    s: &InterlockSettings,
    t0: f64,
    log: &mut Watch,
) -> (f64, Option<f64>) {
    detector.tracks.clear();
    // someone in view as the robot left the last stop is lost from view here
    if std::mem::take(&mut log.was_seen) {
        log.lost_inside = log.lost_far_from_exits(scene, s);
    }
    let static_ranges = lidar.static_ranges(at.truth.pose());
    let sensor = lidar.sensor_pose(at.estimate.pose());
    let (mut t, mut tau) = (t0, 0.0);
    // a person presumed in the room keeps the lamps off from the start
    let mut off: Option<f64> = log.lost_inside.then_some(t0);
    let mut clear_since: Option<f64> = None;
    let mut first_pause_tau = off.map(|_| 0.0);
    while tau < lamps.uv_s {
        let present: Vec<(usize, [f64; 2], f64)> = scene
            .people
            .iter()
            .enumerate()
            .filter_map(|(k, p)| p.at(t).map(|(q, h)| (k, q, h)))
            .collect();
        let bodies: Vec<([f64; 2], f64)> =
            present.iter().flat_map(|(_, q, h)| legs(*q, *h)).collect();
        let ranges = lidar.with_people(at.truth.pose(), &static_ranges, &bodies);
        let scan = lidar.noisy(&ranges);
        let seen = detector.update(sensor, &scan);
        if seen {
            log.last_seen = detector
                .tracks
                .iter()
                .filter(|k| k.hits >= detector.settings.confirm_scans)
                .map(|k| k.position_m)
                .collect();
            log.lost_inside = false;
        } else if std::mem::take(&mut log.was_seen) {
            log.lost_inside = log.lost_far_from_exits(scene, s);
        }
        log.was_seen = seen;
        if seen {
            for (k, _, _) in &present {
                log.people[*k].detected_s.get_or_insert(t);
            }
            if present.is_empty() && off.is_none() {
                log.false_alarms += 1;
            }
            clear_since = None;
        } else if off.is_some() && !log.lost_inside {
            clear_since.get_or_insert(t);
        }
        let mut step = s.tick_s;
        match off {
            None if seen => {
                off = Some(t);
                first_pause_tau.get_or_insert(tau);
                for (k, _, _) in &present {
                    log.people[*k].lamps_off_s.get_or_insert(t);
                }
            }
            None => {
                let dt = s.tick_s.min(lamps.uv_s - tau);
                let tubes = lamps.lit(tau);
                for (k, q, _) in &present {
                    let p = &scene.people[*k];
                    let eye = Point3::new(q[0], q[1], p.eye_height_m);
                    let skin = Point3::new(q[0], q[1], s.skin_height_m);
                    log.people[*k].eye_j_per_m2 += irradiance_at(scene, eye, &tubes) * dt;
                    log.people[*k].skin_j_per_m2 += irradiance_at(scene, skin, &tubes) * dt;
                }
                tau += dt;
                step = dt;
            }
            Some(t_off) if t - t_off > s.max_wait_s => {
                // the room never cleared: the rest of this stop is given up
                log.pauses.push([t_off, t]);
                log.gave_up += 1;
                break;
            }
            Some(t_off) => {
                if clear_since.is_some_and(|c| t - c >= s.resume_after_s) {
                    log.pauses.push([t_off, t]);
                    for e in &mut log.people {
                        if e.lamps_off_s.is_some() && e.resumed_s.is_none() {
                            e.resumed_s = Some(t);
                        }
                    }
                    off = None;
                    clear_since = None;
                }
            }
        }
        t += step;
    }
    (t - t0, first_pause_tau)
}

struct PersonLog {
    detected_s: Option<f64>,
    lamps_off_s: Option<f64>,
    resumed_s: Option<f64>,
    eye_j_per_m2: f64,
    skin_j_per_m2: f64,
}

struct Watch {
    people: Vec<PersonLog>,
    pauses: Vec<[f64; 2]>,
    false_alarms: usize,
    gave_up: usize,
    /// Whether a person was in view at the last tick.
    was_seen: bool,
    /// Where the confirmed tracks were when a person was last in view.
    last_seen: Vec<[f64; 2]>,
    /// A person lost from view away from the exits: presumed in the room.
    lost_inside: bool,
}

impl Watch {
    /// Whether any person last seen was farther than the exit radius from
    /// every exit (with no exit known, a person lost from view has left).
    fn lost_far_from_exits(&self, scene: &Scene, s: &InterlockSettings) -> bool {
        let exits = exits(scene);
        !exits.is_empty()
            && self.last_seen.iter().any(|p| {
                exits
                    .iter()
                    .all(|(lo, hi)| box_distance_m(p, lo, hi) > s.exit_radius_m)
            })
    }
}

/// The room's exits as floor boxes `(min, max)`: its `door` objects'
/// footprints, else the mission's start (beside the door).
fn exits(scene: &Scene) -> Vec<([f64; 2], [f64; 2])> {
    let doors: Vec<_> = scene
        .objects
        .iter()
        .filter(|o| o.class == "door")
        .map(|o| {
            let (lo, hi) = o.bounds();
            ([lo.x, lo.y], [hi.x, hi.y])
        })
        .collect();
    if !doors.is_empty() {
        return doors;
    }
    scene
        .start_pose
        .map(|p| ([p.x_m, p.y_m], [p.x_m, p.y_m]))
        .into_iter()
        .collect()
}

/// Distance from `p` to the box `[lo, hi]` on the floor, m.
fn box_distance_m(p: &[f64; 2], lo: &[f64; 2], hi: &[f64; 2]) -> f64 {
    let dx = (lo[0] - p[0]).max(p[0] - hi[0]).max(0.0);
    let dy = (lo[1] - p[1]).max(p[1] - hi[1]).max(0.0);
    dx.hypot(dy)
}

/// A mission as driven, for [`run_interlock`].
pub(super) struct Timeline<'a> {
    /// The legs driven, in order.
    pub(super) legs: &'a [LegSummary],
    /// What burns at each stop (by stop index).
    pub(super) lamps: &'a [StopLamps],
    /// Where the robot parked at each stop.
    pub(super) parked: &'a [Option<Parked>],
    /// Every column's emitter at the true poses.
    pub(super) true_emitters: &'a [Emitter],
    /// Every column's dwell, s.
    pub(super) dwell: &'a [f64],
}

/// Runs the mission's timeline with the interlock, on the robot's LiDAR
/// map `map`.
pub(super) fn run_interlock(
    scene: &Scene,
    map: &GridMap,
    spec: LidarSpec,
    tl: &Timeline,
    dose: &DoseMatrixSettings,
    s: &InterlockSettings,
    seed: u64,
) -> Result<Safety, MissionError> {
    let (legs_driven, lamps, parked) = (tl.legs, tl.lamps, tl.parked);
    let columns = tl.dwell.len();
    let mut lidar = Lidar::new(scene, spec, seed ^ 0x5afe);
    let mut detector = PersonDetector::new(map, s.detector);
    let mut log = Watch {
        people: scene
            .people
            .iter()
            .map(|_| PersonLog {
                detected_s: None,
                lamps_off_s: None,
                resumed_s: None,
                eye_j_per_m2: 0.0,
                skin_j_per_m2: 0.0,
            })
            .collect(),
        pauses: Vec::new(),
        false_alarms: 0,
        gave_up: 0,
        was_seen: false,
        last_seen: Vec::new(),
        lost_inside: false,
    };
    let mut share = vec![1.0; columns];
    let (mut t, mut paused) = (0.0, 0.0);
    for leg in legs_driven {
        t += leg.time_s;
        let Some(k) = leg.to.checked_sub(1) else {
            continue;
        };
        let (Some(at), Some(l)) = (parked[k].as_ref(), lamps.get(k)) else {
            continue;
        };
        let (took, first_pause) =
            watch_stop(scene, l, at, &mut lidar, &mut detector, s, t, &mut log);
        paused += (took - l.uv_s).max(0.0);
        if let Some(tau) = first_pause {
            for (c, f) in l.delivered(tau) {
                share[c] = f;
            }
        }
        t += took + l.after_s;
    }
    let people = scene
        .people
        .iter()
        .zip(&log.people)
        .map(|(p, l)| {
            let (entered_s, left_s) = p.span_s();
            let eye = uvbot_core::dose_mj_per_cm2(l.eye_j_per_m2);
            let skin = uvbot_core::dose_mj_per_cm2(l.skin_j_per_m2);
            PersonSafety {
                person: p.id.clone(),
                entered_s,
                left_s,
                detected_s: l.detected_s,
                lamps_off_s: l.lamps_off_s,
                resumed_s: l.resumed_s,
                eye_exposure_mj_per_cm2: eye,
                skin_exposure_mj_per_cm2: skin,
                exposure_mj_per_cm2: eye.max(skin),
                limit_mj_per_cm2: uvbot_core::dose_mj_per_cm2(EXPOSURE_LIMIT_J_PER_M2),
            }
        })
        .collect();
    let cut: Vec<f64> = tl.dwell.iter().zip(&share).map(|(d, f)| d * f).collect();
    let cards = uvbot_plan::card_doses(scene, tl.true_emitters, &cut, dose)?;
    let without = super::truth::card_coverage(scene, &cards);
    Ok(Safety {
        people,
        pauses: log.pauses,
        paused_s: paused,
        false_alarms: log.false_alarms,
        stops_given_up: log.gave_up,
        hcr_without_makeup_percent: without.hcr_percent(),
        ocr_without_makeup_percent: without.ocr_percent(),
    })
}

/// What burns at each stop of an arm robot: the stop column's back lamps
/// for the whole stop, the segments in plan order.
pub(super) fn arm_lamps(
    columns: &[uvbot_plan::Column],
    column_stop: &[usize],
    emitters: &[Emitter],
    dwell: &[f64],
    uv_at_stop: &[f64],
    transit_at: &[f64],
) -> Vec<StopLamps> {
    let mut out: Vec<StopLamps> = uv_at_stop
        .iter()
        .zip(transit_at)
        .map(|(&uv_s, &after_s)| StopLamps {
            back: None,
            arm: Vec::new(),
            uv_s,
            after_s,
        })
        .collect();
    for (c, col) in columns.iter().enumerate() {
        let l = &mut out[column_stop[c]];
        match col {
            uvbot_plan::Column::Stop(_) => l.back = Some((c, emitters[c].clone())),
            uvbot_plan::Column::Segment(_) => l.arm.push((c, emitters[c].clone(), dwell[c])),
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn watch_last_seen(at: &[[f64; 2]]) -> Watch {
        Watch {
            people: Vec::new(),
            pauses: Vec::new(),
            false_alarms: 0,
            gave_up: 0,
            was_seen: false,
            last_seen: at.to_vec(),
            lost_inside: false,
        }
    }

    #[test]
    fn a_person_lost_from_view_is_gone_only_beside_a_door() {
        // the clinic's door spans x 0.9–1.8 m at y 0–0.04 m
        let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
        let s = InterlockSettings::default();
        let exits = exits(&scene);
        assert_eq!(exits.len(), 1);
        let (lo, hi) = exits[0];
        assert!((lo[0] - 0.9).abs() < 1e-9 && (hi[0] - 1.8).abs() < 1e-9);
        // distances to the box, by hand
        assert_eq!(box_distance_m(&[1.2, 0.02], &lo, &hi), 0.0);
        assert!((box_distance_m(&[1.2, 0.54], &lo, &hi) - 0.5).abs() < 1e-9);
        assert!((box_distance_m(&[0.6, -0.4], &lo, &hi) - 0.5).abs() < 1e-9);
        // in the doorway or a stride from it: gone; farther in: presumed inside
        for (p, inside) in [
            ([1.0, 0.3], false),
            ([1.2, 0.53], false),
            ([1.2, 0.55], true),
            ([1.0, 1.9], true),
            ([3.0, 0.02], true),
        ] {
            assert_eq!(
                watch_last_seen(&[p]).lost_far_from_exits(&scene, &s),
                inside,
                "{p:?}"
            );
        }
        // of two tracks, one far in is enough
        assert!(watch_last_seen(&[[1.0, 0.3], [1.0, 1.9]]).lost_far_from_exits(&scene, &s));
    }
}
