//! The room's doors, as the interlock knows them: where a person leaves
//! (its exits), and the motion sensor each door carries.

use uvbot_scene::Scene;
use uvbot_sim::Present;

use super::InterlockSettings;

/// The room's exits as floor boxes `(min, max)`: its `door` objects'
/// footprints, else the mission's start (beside the door).
pub(super) fn exits(scene: &Scene) -> Vec<([f64; 2], [f64; 2])> {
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

/// The middle of the first door whose sensor trips this tick: someone
/// present within [`InterlockSettings::door_sensor_m`] of its footprint.
pub(super) fn door_tripped(
    scene: &Scene,
    s: &InterlockSettings,
    present: &[Present],
) -> Option<[f64; 2]> {
    let reach = s.door_sensor_m?;
    scene
        .objects
        .iter()
        .filter(|o| o.class == "door")
        .find_map(|o| {
            let (lo, hi) = o.bounds();
            let (lo, hi) = ([lo.x, lo.y], [hi.x, hi.y]);
            present
                .iter()
                .any(|p| box_distance_m(&p.position_m, &lo, &hi) <= reach)
                .then_some([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])])
        })
}

/// Distance from `p` to the box `[lo, hi]` on the floor, m.
pub(super) fn box_distance_m(p: &[f64; 2], lo: &[f64; 2], hi: &[f64; 2]) -> f64 {
    let dx = (lo[0] - p[0]).max(p[0] - hi[0]).max(0.0);
    let dy = (lo[1] - p[1]).max(p[1] - hi[1]).max(0.0);
    dx.hypot(dy)
}
