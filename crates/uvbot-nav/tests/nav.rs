#![allow(clippy::unwrap_used)]
//! A* against Dijkstra, the tour solver against brute force and DP, and the
//! controller on random rooms.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_core::Pose2;
use uvbot_map::{DistanceField, Footprint, GridMap, Occupancy};
use uvbot_nav::astar::{astar, cost_field, dijkstra, NavGrid, PathFailure};
use uvbot_nav::dwa::{drive, DwaSettings, LegStatus};
use uvbot_nav::tour::{held_karp, improve, solve, tour_cost, TourSettings};

/// A walled room with random rectangular furniture.
fn random_room(rng: &mut ChaCha8Rng, w: usize, h: usize, blocks: usize) -> GridMap {
    let mut m = GridMap::new(0.05, [0.0, 0.0], w, h, Occupancy::Free);
    for j in 0..h {
        for i in 0..w {
            if i == 0 || j == 0 || i == w - 1 || j == h - 1 {
                m.cells[j * w + i] = Occupancy::Occupied;
            }
        }
    }
    for _ in 0..blocks {
        let (bw, bh) = (rng.random_range(2..w / 4), rng.random_range(2..h / 4));
        let (x, y) = (rng.random_range(0..w - bw), rng.random_range(0..h - bh));
        for j in y..y + bh {
            for i in x..x + bw {
                m.cells[j * w + i] = Occupancy::Occupied;
            }
        }
    }
    m
}

/// Least costs from `start` to every cell by Bellman–Ford relaxation
/// (sweeps over all cells until nothing changes), written apart from the
/// planner's best-first search: its own 8-neighbourhood and step lengths;
/// the planner's cost factor and traversability are the definition.
fn relaxed_costs(grid: &NavGrid, start: (usize, usize)) -> Vec<f64> {
    let (w, h) = (grid.map.width, grid.map.height);
    let r = grid.map.resolution_m;
    let mut cost = vec![f64::INFINITY; w * h];
    cost[start.1 * w + start.0] = 0.0;
    loop {
        let mut changed = false;
        for j in 0..h {
            for i in 0..w {
                let c = cost[j * w + i];
                if !c.is_finite() {
                    continue;
                }
                for dj in -1i64..=1 {
                    for di in -1i64..=1 {
                        let (ni, nj) = (i as i64 + di, j as i64 + dj);
                        if (di, dj) == (0, 0)
                            || ni < 0
                            || nj < 0
                            || ni >= w as i64
                            || nj >= h as i64
                        {
                            continue;
                        }
                        let (ni, nj) = (ni as usize, nj as usize);
                        if !grid.traversable(ni, nj) {
                            continue;
                        }
                        let len = if di != 0 && dj != 0 {
                            r * 2f64.sqrt()
                        } else {
                            r
                        };
                        let via = c + len * grid.factor(ni, nj);
                        if via < cost[nj * w + ni] - 1e-12 {
                            cost[nj * w + ni] = via;
                            changed = true;
                        }
                    }
                }
            }
        }
        if !changed {
            return cost;
        }
    }
}

#[test]
fn astar_equals_dijkstra_on_random_queries() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut found, mut queries, mut relaxed_checked) = (0, 0, 0);
    for case in 0..50 {
        let m = random_room(&mut rng, 60, 50, 12);
        let f = DistanceField::new(&m);
        let grid = NavGrid {
            map: &m,
            field: &f,
            robot_radius_m: [0.0, 0.1, 0.2][case % 3],
            penalty_weight: [0.0, 2.0][case % 2],
            penalty_distance_m: 0.5,
        };
        for _ in 0..22 {
            let a = [rng.random_range(0.0..3.0), rng.random_range(0.0..2.5)];
            let b = [rng.random_range(0.0..3.0), rng.random_range(0.0..2.5)];
            queries += 1;
            match (astar(&grid, a, b), dijkstra(&grid, a, b)) {
                (Ok(x), Ok(y)) => {
                    found += 1;
                    assert!(
                        (x.cost - y.cost).abs() < 1e-9 * y.cost.max(1.0),
                        "{} vs {}",
                        x.cost,
                        y.cost
                    );
                    assert!(x.expanded <= y.expanded);
                    // the path is connected, traversable, and its cost is what it says
                    let mut c = 0.0;
                    for w in x.cells.windows(2) {
                        assert!(w[0].0.abs_diff(w[1].0) <= 1 && w[0].1.abs_diff(w[1].1) <= 1);
                        assert!(grid.traversable(w[1].0, w[1].1));
                        let len = if w[0].0 != w[1].0 && w[0].1 != w[1].1 {
                            0.05 * 2f64.sqrt()
                        } else {
                            0.05
                        };
                        c += len * grid.factor(w[1].0, w[1].1);
                    }
                    assert!((c - x.cost).abs() < 1e-9);
                    if grid.penalty_weight == 0.0 {
                        assert!((x.length_m - y.length_m).abs() < 1e-9);
                    }
                    // one full Dijkstra gives the same cost to the goal cell
                    let field = cost_field(&grid, a).unwrap();
                    let (gi, gj) = m.cell_of(b[0], b[1]).unwrap();
                    assert!((field[gj * m.width + gi] - y.cost).abs() < 1e-9);
                    // and so does a relaxation that shares no search code (every 4th query)
                    if queries % 4 == 0 {
                        let (s, g) = (x.cells[0], x.cells[x.cells.len() - 1]);
                        let relaxed = relaxed_costs(&grid, s);
                        assert!(
                            (relaxed[g.1 * m.width + g.0] - x.cost).abs() < 1e-9 * x.cost.max(1.0)
                        );
                        relaxed_checked += 1;
                    }
                }
                (Err(x), Err(y)) => assert_eq!(x, y),
                (x, y) => panic!("A* {x:?} vs Dijkstra {y:?}"),
            }
        }
    }
    assert!(queries >= 1000);
    assert!(found >= 300, "{found} of {queries} queries had a path");
    assert!(relaxed_checked >= 75, "{relaxed_checked}");
}

#[test]
fn astar_reports_occupied_ends() {
    let mut m = GridMap::new(0.05, [0.0, 0.0], 20, 20, Occupancy::Free);
    for j in 0..20 {
        m.cells[j * 20 + 10] = Occupancy::Occupied;
    }
    let f = DistanceField::new(&m);
    let grid = NavGrid {
        map: &m,
        field: &f,
        robot_radius_m: 0.0,
        penalty_weight: 0.0,
        penalty_distance_m: 0.0,
    };
    assert_eq!(
        astar(&grid, [0.52, 0.3], [0.8, 0.3]).unwrap_err(),
        PathFailure::StartOccupied
    );
    assert_eq!(
        astar(&grid, [0.3, 0.3], [0.52, 0.3]).unwrap_err(),
        PathFailure::GoalOccupied
    );
    assert_eq!(
        astar(&grid, [0.3, 0.3], [0.8, 0.3]).unwrap_err(),
        PathFailure::NoPath
    );
    assert_eq!(
        astar(&grid, [-1.0, 0.3], [0.8, 0.3]).unwrap_err(),
        PathFailure::StartOccupied
    );
}

fn random_costs(rng: &mut ChaCha8Rng, n: usize, symmetric: bool) -> Vec<Vec<f64>> {
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|_| (rng.random_range(0.0..5.0), rng.random_range(0.0..5.0)))
        .collect();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let d = (pts[i].0 - pts[j].0).hypot(pts[i].1 - pts[j].1);
                    if symmetric || i == j {
                        d
                    } else {
                        d * rng.random_range(1.0..1.3)
                    }
                })
                .collect()
        })
        .collect()
}

fn brute_force(cost: &[Vec<f64>]) -> f64 {
    fn rec(cost: &[Vec<f64>], order: &mut Vec<usize>, used: &mut Vec<bool>, best: &mut f64) {
        if order.len() == cost.len() {
            *best = best.min(tour_cost(cost, order));
            return;
        }
        for k in 1..cost.len() {
            if !used[k] {
                used[k] = true;
                order.push(k);
                rec(cost, order, used, best);
                order.pop();
                used[k] = false;
            }
        }
    }
    let mut best = f64::INFINITY;
    let mut used = vec![false; cost.len()];
    used[0] = true;
    rec(cost, &mut vec![0], &mut used, &mut best);
    best
}

#[test]
fn tour_matches_brute_force_up_to_eight_stops() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for case in 0..120 {
        let n = 1 + case % 9; // 0..=8 stops besides the start
        let c = random_costs(&mut rng, n, case % 2 == 0);
        let t = solve(&c, &TourSettings::default());
        assert!(t.exact);
        assert_eq!(t.order[0], 0);
        let mut seen = t.order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..n).collect::<Vec<_>>());
        assert!((t.cost - tour_cost(&c, &t.order)).abs() < 1e-9);
        assert!(
            (t.cost - brute_force(&c)).abs() < 1e-9,
            "case {case}: {} vs {}",
            t.cost,
            brute_force(&c)
        );
    }
}

#[test]
fn heuristic_within_five_percent_of_dp_from_nine_stops() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut worst: f64 = 0.0;
    for case in 0..40 {
        let n = 10 + case % 4; // 9..=12 stops
        let c = random_costs(&mut rng, n, case % 2 == 0);
        let heuristic = solve(&c, &TourSettings { exact_max_stops: 0 });
        assert!(!heuristic.exact);
        let exact = held_karp(&c);
        let gap = heuristic.cost / exact.cost - 1.0;
        assert!(gap > -1e-9, "heuristic below the optimum: {gap}");
        worst = worst.max(gap);
        assert!(gap <= 0.05, "case {case}: {:.1} %", 100.0 * gap);
    }
    eprintln!("worst heuristic gap on 9–12 stops: {:.2} %", 100.0 * worst);
    // 2-opt never makes a tour worse
    let c = random_costs(&mut rng, 30, true);
    let mut order: Vec<usize> = (0..30).collect();
    let before = tour_cost(&c, &order);
    improve(&c, &mut order);
    assert!(tour_cost(&c, &order) <= before);
}

/// The paper's chassis, 0.8 m × 0.6 m.
const CHASSIS: Footprint = Footprint {
    length_m: 0.8,
    width_m: 0.6,
};

/// The grid the controller tests plan on: the chassis's half width as the
/// robot's radius, a clearance penalty out to 0.6 m.
fn chassis_grid<'a>(m: &'a GridMap, f: &'a DistanceField) -> NavGrid<'a> {
    NavGrid {
        map: m,
        field: f,
        robot_radius_m: 0.3,
        penalty_weight: 2.0,
        penalty_distance_m: 0.6,
    }
}

#[test]
fn controller_reaches_goals_in_random_rooms_without_collision() {
    // today all 24 seeded legs arrive on the exact tests
    let exact = DwaSettings {
        clearance_m: 0.0,
        ..DwaSettings::default()
    };
    assert_eq!(random_room_legs(&exact), 24);
    // and keeping 5 cm when turning on the spot (the default), a leg that
    // cannot so driven on the exact tests
    assert_eq!(random_room_legs(&DwaSettings::default()), 24);
}

/// Drives 24 legs between seeded free poses of seeded rooms: none collides,
/// every one that arrives is within tolerance, backing out finds the
/// turnable pose nearest the end; returns how many arrive.
fn random_room_legs(s: &DwaSettings) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let fp = CHASSIS;
    let (mut reached, mut legs) = (0, 0);
    for _ in 0..6 {
        let m = random_room(&mut rng, 120, 100, 5);
        let f = DistanceField::new(&m);
        let grid = chassis_grid(&m, &f);
        let free_pose = |rng: &mut ChaCha8Rng| loop {
            let p = Pose2::new(
                rng.random_range(0.4..5.6),
                rng.random_range(0.4..4.6),
                rng.random_range(-3.1..3.1),
            );
            if !fp.collides(&m, &f, p.x_m, p.y_m, p.yaw_rad) {
                return p;
            }
        };
        for _ in 0..4 {
            let (a, b) = (free_pose(&mut rng), free_pose(&mut rng));
            let leg = drive(&grid, &fp, a, b, s);
            legs += 1;
            for p in &leg.trajectory {
                assert!(
                    !fp.collides(&m, &f, p.x_m, p.y_m, p.yaw_rad),
                    "collision at {p:?}"
                );
            }
            // backing out: to a turnable pose of the trajectory, the nearest
            // one to its end (within the margin), or to its start
            let turnable = |p: &Pose2| fp.turnable_keeping(&m, &f, p.x_m, p.y_m, s.clearance_m);
            let i = uvbot_nav::dwa::backout_index(&leg.trajectory, &turnable);
            if i > 0 || turnable(&leg.trajectory[0]) {
                assert!(turnable(&leg.trajectory[i]));
            }
            let later = (i + 6..leg.trajectory.len())
                .filter(|&k| turnable(&leg.trajectory[k]))
                .count();
            assert_eq!(later, 0, "a turnable pose nearer the end was skipped");
            match leg.status {
                LegStatus::Reached => {
                    reached += 1;
                    assert!(leg.final_error_m <= 0.05 && leg.final_error_rad <= 5f64.to_radians());
                    assert!(leg.time_s * s.max_speed_m_per_s >= leg.driven_m - 1e-9);
                }
                LegStatus::NoPath => {}
                other => {
                    assert!(
                        leg.final_error_m <= 0.10,
                        "{other:?} {:.2} m off",
                        leg.final_error_m
                    );
                    eprintln!(
                        "leg {a:?} → {b:?}: {other:?} after {:.1} s, {:.2} m off",
                        leg.time_s, leg.final_error_m
                    )
                }
            }
        }
    }
    // random goals include spots wedged against furniture where a 60 × 80 cm
    // chassis cannot turn; those end as a named `Stuck`, never in collision
    assert_eq!(legs, 24);
    reached
}

#[test]
fn turnable_is_free_at_every_heading_and_only_then() {
    // against the footprint checked at 3 600 tenths of a degree, on poses
    // within centimetres of turning's limit in seeded rooms: where
    // `turnable` says yes, every heading is free; where it says no, a
    // slightly larger chassis (1 mm a side, more than a tenth of a degree
    // can miss) is blocked at some heading
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let fp = CHASSIS;
    let big = Footprint {
        length_m: 0.802,
        width_m: 0.602,
    };
    let headings = |fp: &Footprint, m: &GridMap, f: &DistanceField, p: &Pose2| {
        (0..3600).all(|k| {
            let yaw = k as f64 * std::f64::consts::TAU / 3600.0;
            !fp.collides(m, f, p.x_m, p.y_m, yaw)
        })
    };
    let (mut yes, mut no) = (0, 0);
    for _ in 0..8 {
        let m = random_room(&mut rng, 120, 100, 6);
        let f = DistanceField::new(&m);
        let mut here = 0;
        while here < 40 {
            let p = Pose2::new(rng.random_range(0.3..5.7), rng.random_range(0.3..4.7), 0.0);
            let Some((i, j)) = m.cell_of(p.x_m, p.y_m) else {
                continue;
            };
            if !(0.5..0.6).contains(&f.at(i, j)) {
                continue;
            }
            here += 1;
            if fp.turnable(&m, &f, p.x_m, p.y_m) {
                yes += 1;
                assert!(headings(&fp, &m, &f, &p), "turnable at {p:?} but blocked");
            } else {
                no += 1;
                assert!(
                    !headings(&big, &m, &f, &p),
                    "not turnable at {p:?} but free"
                );
            }
        }
    }
    assert!(yes >= 40 && no >= 40, "{yes} turnable, {no} not");
}

#[test]
fn goals_just_too_tight_to_turn_on_are_reached_at_their_heading() {
    // goals a few centimetres inside the limit of turning (their pre-goal on
    // the heading line at most 10 cm away), driven to from free poses
    // around them: the last straight stretch must not leave the heading
    // off at a goal where the chassis cannot turn it right
    let mut rng = ChaCha8Rng::seed_from_u64(33);
    let fp = CHASSIS;
    let s = DwaSettings::default();
    let (mut legs, mut reached) = (0, 0);
    while legs < 100 {
        let m = random_room(&mut rng, 120, 100, 6);
        let f = DistanceField::new(&m);
        let grid = chassis_grid(&m, &f);
        let collides = |p: &Pose2| fp.collides(&m, &f, p.x_m, p.y_m, p.yaw_rad);
        let turnable = |p: &Pose2| fp.turnable_keeping(&m, &f, p.x_m, p.y_m, s.clearance_m);
        let mut here = 0;
        for _ in 0..20_000 {
            if here == 5 {
                break;
            }
            let goal = Pose2::new(
                rng.random_range(0.4..5.6),
                rng.random_range(0.4..4.6),
                rng.random_range(-3.1..3.1),
            );
            if collides(&goal) || turnable(&goal) {
                continue;
            }
            let Some(pre) = uvbot_nav::dwa::line_exit(&goal, &collides, &turnable) else {
                continue;
            };
            if pre.distance(&goal) > 0.1 {
                continue;
            }
            // a start 0.3-1.5 m away where the chassis can turn
            let Some(start) = (0..200).find_map(|_| {
                let (r, a) = (rng.random_range(0.3..1.5), rng.random_range(-3.1..3.1));
                let p = Pose2::new(
                    goal.x_m + r * f64::cos(a),
                    goal.y_m + r * f64::sin(a),
                    rng.random_range(-3.1..3.1),
                );
                (m.cell_of(p.x_m, p.y_m).is_some() && !collides(&p) && turnable(&p)).then_some(p)
            }) else {
                continue;
            };
            let leg = drive(&grid, &fp, start, goal, &s);
            if leg.status == LegStatus::NoPath {
                continue;
            }
            here += 1;
            legs += 1;
            assert!(leg.trajectory.iter().all(|p| !collides(p)));
            if leg.status == LegStatus::Reached {
                reached += 1;
            } else {
                // one that got there must not fail on the last turn
                assert!(
                    leg.final_error_m > 0.1,
                    "{start:?} → {goal:?}: {:?} {:.3} m, {:.1}° off at the goal",
                    leg.status,
                    leg.final_error_m,
                    leg.final_error_rad.to_degrees()
                );
                eprintln!(
                    "{start:?} → {goal:?}: {:?}, {:.3} m, {:.1}° off",
                    leg.status,
                    leg.final_error_m,
                    leg.final_error_rad.to_degrees()
                );
            }
        }
    }
    // today 96 of the 100 arrive; the 4 others never get near (a goal in a
    // pocket the window cannot enter), as in the random rooms above
    assert!(reached >= 95, "{reached} of {legs} tight goals reached");
}
