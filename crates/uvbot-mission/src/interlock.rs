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

use uvbot_localize::{DetectorSettings, PersonDetector};
use uvbot_sense::LidarSpec;
use uvbot_sim::people::exposure_rate;
use uvbot_sim::{present_at, Lidar, ParkedScanner, Present};

use super::drive::Parked;
use super::*;
use doors::{box_distance_m, door_tripped, exits};

mod doors;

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
    /// The scanner the interlock watches with beside the robot's front one
    /// (the localization's): default [`LidarSpec::rear`], the blind sector
    /// behind covered; `None` watches with the front one alone.
    pub rear_lidar: Option<LidarSpec>,
    /// Skin point height, m. Default 1.1.
    pub skin_height_m: f64,
    /// The longest wait for the room to clear at one stop, s; past it the
    /// stop's remaining dose is given up (and reported), and the round
    /// ends there: someone who stays is not waited for again at every
    /// later stop (their dose is reported lost; ET counts the time spent).
    /// Default 3600.
    pub max_wait_s: f64,
    /// A person lost from view nearer than this to an exit has left; one
    /// lost farther in is presumed still in the room, m. Default 0.5 (about
    /// a stride: a person walking out is last seen in the doorway).
    pub exit_radius_m: f64,
    /// A motion sensor at each of the room's doors (its `door` objects), as
    /// UV rooms have: it trips while anyone stands within this distance of
    /// the door's footprint, m. Default 0.6 (the threshold and the leaf's
    /// swing). It is what sees a person opening the door while the robot
    /// stands in the doorway: the scanners cannot tell her legs from the
    /// door's cells of their map. `None`: no door sensor.
    pub door_sensor_m: Option<f64>,
}

impl Default for InterlockSettings {
    fn default() -> Self {
        InterlockSettings {
            resume_after_s: 30.0,
            tick_s: 0.1,
            detector: DetectorSettings::default(),
            rear_lidar: Some(LidarSpec::rear()),
            skin_height_m: 1.1,
            max_wait_s: 3600.0,
            exit_radius_m: 0.5,
            door_sensor_m: Some(0.6),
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
    /// The first tick at which the robot watched with them in the room (at
    /// a stop: it does not watch while it drives, lamps off), s.
    pub watched_from_s: Option<f64>,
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
    /// delivered; the figures without make-up below do not). The first
    /// one ends the round.
    pub stops_given_up: usize,
    /// Stops after the round ended (someone stayed past a stop's longest
    /// wait): no lamp lit, the arm at rest, the tour driven back to the
    /// dock; their dose is lost (in the figures without make-up).
    pub stops_skipped: usize,
    /// Their lamps-on and arm-transit time, which ET does not count, s.
    pub skipped_s: f64,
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

/// One stop's clock under the interlock: mission time, lamps-on time so
/// far, and whether (since when) the lamps are off.
struct StopClock<'a> {
    scene: &'a Scene,
    s: &'a InterlockSettings,
    lamps: &'a StopLamps,
    t: f64,
    tau: f64,
    off: Option<f64>,
    clear_since: Option<f64>,
    first_pause_tau: Option<f64>,
}

impl StopClock<'_> {
    /// Notes what the detector said this tick: who was seen when, false
    /// alarms, since when the room has looked clear.
    fn note(&mut self, seen: bool, present: &[Present], log: &mut Watch) {
        for p in present {
            log.people[p.index].watched_from_s.get_or_insert(self.t);
        }
        if seen {
            for p in present {
                log.people[p.index].detected_s.get_or_insert(self.t);
            }
            if present.is_empty() && self.off.is_none() {
                log.false_alarms += 1;
            }
            self.clear_since = None;
        } else if self.off.is_some() && !log.lost_inside {
            self.clear_since.get_or_insert(self.t);
        }
    }

    /// One tick: the lamps go off on a sighting, burn (and expose whoever
    /// is present) while the room is clear, come back on once it has
    /// looked clear long enough. Returns false when the stop's rest is
    /// given up.
    fn tick(&mut self, seen: bool, present: &[Present], log: &mut Watch) -> bool {
        let s = self.s;
        let mut step = s.tick_s;
        match self.off {
            None if seen => {
                self.off = Some(self.t);
                self.first_pause_tau.get_or_insert(self.tau);
                for p in present {
                    log.people[p.index].lamps_off_s.get_or_insert(self.t);
                }
            }
            None => {
                let dt = s.tick_s.min(self.lamps.uv_s - self.tau);
                let tubes = self.lamps.lit(self.tau);
                for p in present {
                    let [eye, skin] = exposure_rate(self.scene, p, &tubes, s.skin_height_m);
                    log.people[p.index].eye_j_per_m2 += eye * dt;
                    log.people[p.index].skin_j_per_m2 += skin * dt;
                }
                self.tau += dt;
                step = dt;
            }
            Some(t_off) if self.t - t_off > s.max_wait_s => {
                // the room never cleared: the rest of this stop is given up
                log.pauses.push([t_off, self.t]);
                log.gave_up += 1;
                return false;
            }
            Some(t_off) => {
                if self
                    .clear_since
                    .is_some_and(|c| self.t - c >= s.resume_after_s)
                {
                    log.pauses.push([t_off, self.t]);
                    for e in &mut log.people {
                        if e.lamps_off_s.is_some() && e.resumed_s.is_none() {
                            e.resumed_s = Some(self.t);
                        }
                    }
                    self.off = None;
                    self.clear_since = None;
                }
            }
        }
        self.t += step;
        true
    }
}

/// What the interlock watches with, over a whole mission.
struct Watcher<'a> {
    scene: &'a Scene,
    s: &'a InterlockSettings,
    /// The robot's scanners, front first (the simulator's: they read the
    /// true room).
    lidars: Vec<Lidar>,
    detector: PersonDetector,
    log: Watch,
}

impl Watcher<'_> {
    /// One stop watched tick by tick from mission time `t0`: returns the
    /// time it took (lamps on + pauses) and the lamps-on time delivered
    /// before the first pause.
    fn watch_stop(&mut self, lamps: &StopLamps, at: &Parked, t0: f64) -> (f64, Option<f64>) {
        let (scene, s) = (self.scene, self.s);
        self.detector.tracks.clear();
        // someone in view as the robot left the last stop is lost from view here
        if std::mem::take(&mut self.log.was_seen) {
            self.log.lost_inside = self.log.lost_in_the_room(scene, s);
        }
        // the robot knows where its scanners are only from its estimate
        let sensors: Vec<Pose2> = (self.lidars.iter())
            .map(|l| l.spec.sensor_pose(at.estimate.pose()))
            .collect();
        let mut scanners: Vec<ParkedScanner> = (self.lidars.iter_mut())
            .map(|l| ParkedScanner::new(l, at.truth))
            .collect();
        // a person presumed in the room keeps the lamps off from the start
        let off = self.log.lost_inside.then_some(t0);
        let mut clock = StopClock {
            scene,
            s,
            lamps,
            t: t0,
            tau: 0.0,
            off,
            clear_since: None,
            first_pause_tau: off.map(|_| 0.0),
        };
        while clock.tau < lamps.uv_s {
            let present = present_at(scene, clock.t);
            let scans: Vec<_> = scanners.iter_mut().map(|s| s.scan(&present)).collect();
            let views: Vec<(Pose2, &uvbot_sense::Scan)> =
                sensors.iter().copied().zip(&scans).collect();
            let door = door_tripped(scene, s, &present);
            let seen = self.detector.update_from(&views) || door.is_some();
            self.log.sighting(seen, &self.detector, door, scene, s);
            clock.note(seen, &present, &mut self.log);
            if !clock.tick(seen, &present, &mut self.log) {
                break;
            }
        }
        (clock.t - t0, clock.first_pause_tau)
    }
}

struct PersonLog {
    watched_from_s: Option<f64>,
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
    /// The last sighting was a door sensor's with nobody known inside:
    /// someone came in (the sensor cannot tell in from out), presumed in
    /// the room until the scanners see them or the door trips again.
    came_in: bool,
}

impl Watch {
    /// Nothing seen yet, for the scene's people.
    fn new(scene: &Scene) -> Watch {
        Watch {
            people: scene
                .people
                .iter()
                .map(|_| PersonLog {
                    watched_from_s: None,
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
            came_in: false,
        }
    }

    /// Notes whether a person is in view this tick: where the confirmed
    /// tracks are (and the door whose sensor tripped) while one is, whether
    /// the last one was lost far from the exits when none is.
    fn sighting(
        &mut self,
        seen: bool,
        detector: &PersonDetector,
        door: Option<[f64; 2]>,
        scene: &Scene,
        s: &InterlockSettings,
    ) {
        if seen {
            let tracks: Vec<[f64; 2]> = detector
                .tracks
                .iter()
                .filter(|k| k.hits >= detector.settings.confirm_scans && k.misses == 0)
                .map(|k| k.position_m)
                .collect();
            // the door alone, with nobody known inside: someone coming in
            let known_inside = self.was_seen || self.lost_inside;
            if !self.was_seen {
                self.came_in = door.is_some() && tracks.is_empty() && !known_inside;
            } else if !tracks.is_empty() {
                self.came_in = false;
            }
            self.last_seen = tracks.into_iter().chain(door).collect();
            self.lost_inside = false;
        } else if std::mem::take(&mut self.was_seen) {
            self.lost_inside = self.lost_in_the_room(scene, s);
        }
        self.was_seen = seen;
    }

    /// Whether someone lost from view now is presumed still in the room:
    /// they came in through the door unseen by the scanners, or were last
    /// seen away from the exits.
    fn lost_in_the_room(&self, scene: &Scene, s: &InterlockSettings) -> bool {
        self.came_in || self.lost_far_from_exits(scene, s)
    }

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
    let mut w = Watcher {
        scene,
        s,
        lidars: std::iter::once(spec)
            .chain(s.rear_lidar)
            .enumerate()
            .map(|(k, l)| Lidar::new(scene, l, seed ^ 0x5afe ^ ((k as u64) << 32)))
            .collect(),
        detector: PersonDetector::new(map, s.detector),
        log: Watch::new(scene),
    };
    let mut share = vec![1.0; tl.dwell.len()];
    let (mut t, mut paused) = (0.0, 0.0);
    let (mut skipped, mut skipped_s) = (0, 0.0);
    for leg in tl.legs {
        t += leg.time_s;
        let Some(k) = leg.to.checked_sub(1) else {
            continue;
        };
        let (Some(at), Some(l)) = (tl.parked[k].as_ref(), tl.lamps.get(k)) else {
            continue;
        };
        if w.log.gave_up > 0 {
            // the round has ended: someone stayed past a stop's longest
            // wait, so no lamp is lit again and the arm rests; the robot
            // drives its tour back to the dock
            for (c, _) in l.delivered(0.0) {
                share[c] = 0.0;
            }
            skipped += 1;
            skipped_s += l.uv_s + l.after_s;
            continue;
        }
        let (took, first_pause) = w.watch_stop(l, at, t);
        paused += (took - l.uv_s).max(0.0);
        if let Some(tau) = first_pause {
            for (c, f) in l.delivered(tau) {
                share[c] = f;
            }
        }
        t += took + l.after_s;
    }
    let log = w.log;
    let people = person_accounts(scene, &log);
    let cut: Vec<f64> = tl.dwell.iter().zip(&share).map(|(d, f)| d * f).collect();
    let cards = uvbot_plan::card_doses(scene, tl.true_emitters, &cut, dose)?;
    let without = uvbot_sim::card_coverage(scene, &cards);
    Ok(Safety {
        people,
        pauses: log.pauses,
        paused_s: paused,
        false_alarms: log.false_alarms,
        stops_given_up: log.gave_up,
        stops_skipped: skipped,
        skipped_s,
        hcr_without_makeup_percent: without.hcr_percent(),
        ocr_without_makeup_percent: without.ocr_percent(),
    })
}

/// Each person's encounter with the robot, from the watch's log.
fn person_accounts(scene: &Scene, log: &Watch) -> Vec<PersonSafety> {
    scene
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
                watched_from_s: l.watched_from_s,
                detected_s: l.detected_s,
                lamps_off_s: l.lamps_off_s,
                resumed_s: l.resumed_s,
                eye_exposure_mj_per_cm2: eye,
                skin_exposure_mj_per_cm2: skin,
                exposure_mj_per_cm2: eye.max(skin),
                limit_mj_per_cm2: uvbot_core::dose_mj_per_cm2(EXPOSURE_LIMIT_J_PER_M2),
            }
        })
        .collect()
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
mod tests;
