#![allow(clippy::unwrap_used)]
//! `compare` plans the arm's sweeps once, for every target object, and gives
//! Armbot-H its hotspots' part: that part must be the plan of the hotspots
//! alone, stop for stop and segment for segment.

#[test]
fn a_plan_restricted_to_some_objects_is_the_plan_of_those_objects() {
    let scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    let arm = uvbot_arm::Arm::for_robot(&scene.robot).unwrap();
    let all: Vec<usize> = (0..scene.objects.len())
        .filter(|&i| scene.objects[i].target)
        .collect();
    let hot: Vec<usize> = all
        .iter()
        .copied()
        .filter(|&i| scene.objects[i].hotspot)
        .collect();
    assert!(hot.len() > 3 && hot.len() < all.len());
    let whole = uvbot_arm::plan_sweeps(&scene, &arm, &all);
    let direct = uvbot_arm::plan_sweeps(&scene, &arm, &hot);
    let part = whole.restricted_to(&hot);
    assert!(!direct.segments.is_empty() && direct.stops.len() < whole.stops.len());
    assert_eq!(format!("{part:?}"), format!("{direct:?}"));
}
