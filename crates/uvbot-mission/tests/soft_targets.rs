//! Soft targets (issue 11): at a surface price the plan leaves short only
//! what costs more than the price, is never longer than the hard plan,
//! and at a price no point is worth becomes the hard plan again.
#![allow(clippy::unwrap_used)]

use uvbot_plan::{plan_where, ArmObjects, LampStops, PlanSettings, Policy, SurfacePrice};

#[test]
fn soft_targets_leave_short_only_what_costs_more_than_its_price() {
    let mut scene = uvbot_scene::builtin("clinic-room").unwrap().unwrap();
    scene.points_per_m2 = 100.0;
    let room = uvbot_mission::Room::new(&scene).unwrap();
    let plan_at = |price: Option<(f64, f64)>| {
        let s = PlanSettings {
            // no lamp-only stops: no pruning, so both plans have the same columns
            policy: Policy {
                arm_objects: ArmObjects::Hotspots,
                lamp_stops: LampStops::Off,
                ..Policy::default()
            },
            surface_price: price.map(|(h, o)| SurfacePrice {
                hotspot_s_per_m2: h,
                other_s_per_m2: o,
            }),
            ..Default::default()
        };
        plan_where(&scene, &s, &|q| room.admissible(q), &()).unwrap()
    };
    let hard = plan_at(None);
    let soft = plan_at(Some((10.0 * 3600.0, 2.0 * 3600.0)));
    let priceless = plan_at(Some((1e9, 1e9)));
    assert_eq!(hard.columns, soft.columns);
    assert_eq!(
        hard.solution.unreachable_rows,
        soft.solution.unreachable_rows
    );
    assert!(hard.solution.short_rows.is_empty());

    // the hard plan is feasible for the soft LP at no penalty: the soft
    // optimum (time plus the price of what it leaves short) is no dearer
    let dose = soft.matrix.mul(&soft.solution.dwell_s);
    let mut penalty = 0.0;
    for &i in &soft.solution.short_rows {
        let (t, p) = (soft.target_j_per_m2[i], soft.shortfall_price[i]);
        assert!(dose[i] < t, "short row {i} is met");
        assert!(p.is_finite());
        penalty += p * (t - dose[i]);
    }
    let hard_time = hard.solution.total_s;
    assert!(
        soft.solution.total_s + penalty <= hard_time * (1.0 + 1e-6),
        "soft {} + {penalty} against hard {hard_time}",
        soft.solution.total_s
    );
    // not vacuous: some points are left short, and the plan is shorter for it
    assert!(
        soft.solution.short_rows.len() >= 5,
        "{}",
        soft.solution.short_rows.len()
    );
    assert!(soft.uv_time_s() < 0.95 * hard.uv_time_s());
    // every other point taken on meets its target
    for (i, d) in dose.iter().enumerate() {
        let skipped = soft.solution.unreachable_rows.binary_search(&i).is_ok()
            || soft.solution.short_rows.binary_search(&i).is_ok();
        if !skipped {
            assert!(*d >= soft.target_j_per_m2[i] * (1.0 - 1e-6), "row {i}: {d}");
        }
    }
    // at a price no point costs, the soft plan is the hard one
    assert!(priceless.solution.short_rows.is_empty());
    let rel = (priceless.solution.total_s - hard_time).abs() / hard_time;
    assert!(rel < 1e-6, "{rel}");
}
