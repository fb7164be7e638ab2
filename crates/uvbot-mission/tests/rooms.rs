//! The built-in rooms plan end to end (at a coarse density, to keep the suite fast):
//! every reachable point meets its target on the verified plan, unreachable points
//! are named, and the same seed gives byte-identical files.
#![allow(clippy::unwrap_used)]

use uvbot_mission::{output, plan, PlanSettings};

fn coarse(name: &str, seed: u64) -> uvbot_scene::Scene {
    let mut s = uvbot_scene::builtin(name).unwrap().unwrap();
    s.points_per_m2 = 40.0;
    s.seed = seed;
    s
}

#[test]
fn both_rooms_meet_every_reachable_target() {
    for name in uvbot_scene::BUILTIN_NAMES {
        let scene = coarse(name, 1);
        let p = plan(&scene, &PlanSettings::default(), &()).unwrap();
        let mut unreachable = vec![false; p.points.points.len()];
        for &r in &p.solution.unreachable_rows {
            unreachable[r] = true;
        }
        let mut met = 0;
        for (k, pt) in p.points.points.iter().enumerate() {
            if !unreachable[k] {
                // recomputed here from the matrix, independently of the solver's own check
                let dose: f64 = p
                    .matrix
                    .row(k)
                    .map(|(j, v)| v * p.solution.dwell_s[j])
                    .sum();
                assert!(
                    dose >= pt.target_j_per_m2 * (1.0 - 1e-6),
                    "{name}: point {k} {dose} < {}",
                    pt.target_j_per_m2
                );
                met += 1;
            }
        }
        assert!(
            met as f64 > 0.8 * p.points.points.len() as f64,
            "{name}: only {met} reachable"
        );
        for (j, &dt) in p.solution.dwell_s.iter().enumerate() {
            assert!(
                dt >= p.lower_bound_s[j] * (1.0 - 1e-9) && dt <= p.upper_bound_s[j] * (1.0 + 1e-9)
            );
        }
        // every stop lasts at least as long as the arm sweeps there (the back
        // lamps burn throughout), and the UV time is the stops' time
        let mut arm_at = vec![0.0; p.arm.stops.len()];
        let mut stop_t = vec![f64::NAN; p.arm.stops.len()];
        for (c, col) in p.columns.iter().enumerate() {
            match *col {
                uvbot_mission::Column::Segment(k) => {
                    arm_at[p.arm.segments[k].stop] += p.solution.dwell_s[c]
                }
                uvbot_mission::Column::Stop(k) => stop_t[k] = p.solution.dwell_s[c],
            }
        }
        for (k, (a, t)) in arm_at.iter().zip(&stop_t).enumerate() {
            assert!(
                *t >= a * (1.0 - 1e-6),
                "{name}: stop {k} lasts {t} s < its sweeps' {a} s"
            );
        }
        assert!((p.uv_time_s() - stop_t.iter().sum::<f64>()).abs() < 1e-6);
        let s = output::summarize(&scene, &p, 1e-3);
        let named: usize = s.objects.iter().map(|o| o.unreachable_points).sum();
        assert_eq!(
            named,
            p.solution.unreachable_rows.len(),
            "every unreachable point is named by object"
        );
    }
}

#[test]
fn same_seed_same_bytes() {
    let dir = std::env::temp_dir().join(format!("uvbot-determinism-{}", std::process::id()));
    let mut files = Vec::new();
    for run in 0..2 {
        let scene = coarse("clinic-room", 7);
        let p = plan(&scene, &PlanSettings::default(), &()).unwrap();
        let s = output::summarize(&scene, &p, 1e-3);
        let d = dir.join(run.to_string());
        output::write_plan(&scene, &p, &s, &d).unwrap();
        files.push(
            ["plan.json", "points.csv", "cards.csv"].map(|f| std::fs::read(d.join(f)).unwrap()),
        );
    }
    assert!(
        files[0] == files[1],
        "outputs differ between runs with the same seed"
    );
    std::fs::remove_dir_all(&dir).ok();
}
