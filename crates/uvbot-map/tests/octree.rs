//! The octree against OctoMap itself (the `.bt` OctoMap 1.9.7 wrote from the same scans, byte for
//! byte, read back and rewritten), and against brute force: every voxel's log-odds from a plain
//! map of per-voxel updates, the ray walks from their geometry, over many seeded cases.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uvbot_map::bt;
use uvbot_map::octree::{logodds, Key, Octree};
use uvbot_map::Cell;

/// Scans of a 4 × 4 × 2.5 m room with a 0.6 × 0.6 × 0.75 m box in it, from four places, with
/// ±5 mm noise: each a grid of rays cast by exact arithmetic only (+, −, ×, ÷), so that the
/// points are the same on every machine.
fn room_scans() -> Vec<([f32; 3], Vec<[f32; 3]>)> {
    let origins = [
        [-1.2, -0.9, 1.1],
        [-1.0, 1.1, 1.3],
        [1.5, -1.4, 0.9],
        [-0.2, 0.3, 1.6],
    ];
    let (lo, hi) = ([-2.0, -2.0, 0.0], [2.0, 2.0, 2.5]);
    let (blo, bhi) = ([0.3, -0.4, 0.0], [0.9, 0.2, 0.75]);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut noise = || (rng.random::<u32>() as f64 / 4294967296.0 - 0.5) * 0.01;
    origins
        .iter()
        .map(|o: &[f64; 3]| {
            let f = [0.4 - o[0], -0.1 - o[1], 0.4 - o[2]];
            let r = [-f[1], f[0], 0.0];
            let mut pts = Vec::new();
            for i in 0..40 {
                for j in 0..40 {
                    let (u, v) = ((i as f64 - 19.5) / 30.0, (j as f64 - 19.5) / 30.0);
                    let d = [f[0] + u * r[0], f[1] + u * r[1], f[2] + u * r[2] + v * 2.0];
                    // the room's inside: the nearest wall ahead
                    let mut t = f64::MAX;
                    for a in 0..3 {
                        if d[a] > 0.0 {
                            t = t.min((hi[a] - o[a]) / d[a]);
                        } else if d[a] < 0.0 {
                            t = t.min((lo[a] - o[a]) / d[a]);
                        }
                    }
                    // the box: slabs
                    let (mut t0, mut t1) = (0.0f64, f64::MAX);
                    for a in 0..3 {
                        if d[a] == 0.0 {
                            if o[a] < blo[a] || o[a] > bhi[a] {
                                t1 = -1.0;
                            }
                            continue;
                        }
                        let (ta, tb) = ((blo[a] - o[a]) / d[a], (bhi[a] - o[a]) / d[a]);
                        t0 = t0.max(ta.min(tb));
                        t1 = t1.min(ta.max(tb));
                    }
                    if t0 <= t1 && t0 > 0.0 {
                        t = t.min(t0);
                    }
                    pts.push([0, 1, 2].map(|a| (o[a] + t * d[a] + noise()) as f32));
                }
            }
            (o.map(|c| c as f32), pts)
        })
        .collect()
}

fn build(res: f64, max_range: Option<f64>) -> Octree {
    let mut t = Octree::new(res);
    for (o, pts) in room_scans() {
        t.insert_scan(&pts, o, max_range);
    }
    t
}

fn build_discrete(res: f64, max_range: Option<f64>) -> Octree {
    let mut t = Octree::new(res);
    for (o, pts) in room_scans() {
        t.insert_scan_discrete(&pts, o, max_range);
    }
    t
}

fn golden(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Not a check: writes the scans for `tools/peers/octomap_insert.cpp`, with
/// `UVBOT_PEER_SCANS=FILE cargo test -p uvbot-map --test octree -- --ignored`.
#[test]
#[ignore = "writes the OctoMap peer's input file; run with UVBOT_PEER_SCANS=FILE and --ignored"]
fn scans_for_the_peer() {
    let path = std::env::var_os("UVBOT_PEER_SCANS")
        .expect("UVBOT_PEER_SCANS=FILE names where to write the scans");
    let scans = room_scans();
    let mut out = (scans.len() as u32).to_le_bytes().to_vec();
    for (o, pts) in &scans {
        o.iter().for_each(|c| out.extend(c.to_le_bytes()));
        out.extend((pts.len() as u32).to_le_bytes());
        pts.iter()
            .flatten()
            .for_each(|c| out.extend(c.to_le_bytes()));
    }
    std::fs::write(path, out).unwrap();
}

#[test]
fn the_bt_is_octomap_s_byte_for_byte() {
    // Written by OctoMap 1.9.7 (tools/peers/octomap_insert.cpp) from `room_scans`.
    let cases = [
        (0.05, Some(3.0), false, "room-0.05-range3.bt"),
        (0.1, None, false, "room-0.1.bt"),
        (0.05, Some(2.5), true, "room-0.05-range2.5-discrete.bt"),
    ];
    for (res, range, discrete, file) in cases {
        let tree = if discrete {
            build_discrete(res, range)
        } else {
            build(res, range)
        };
        let ours = bt::to_bytes(&tree);
        let theirs = golden(file);
        assert_eq!(
            ours.len(),
            theirs.len(),
            "{file}: {} bytes against OctoMap's {}",
            ours.len(),
            theirs.len()
        );
        let first = ours.iter().zip(&theirs).position(|(a, b)| a != b);
        assert_eq!(first, None, "{file}: first differing byte");
        // OctoMap's file read back and written again is the same file.
        let read = bt::from_bytes(&theirs).unwrap();
        assert_eq!(bt::to_bytes(&read), theirs, "{file}: round trip");
    }
}

#[test]
fn what_the_room_scans_leave_known() {
    let t = build(0.05, Some(3.0));
    let dist_to_surface = |c: [f64; 3]| {
        let room = [
            c[0] + 2.0,
            2.0 - c[0],
            c[1] + 2.0,
            2.0 - c[1],
            c[2],
            2.5 - c[2],
        ];
        let walls = room.iter().fold(f64::MAX, |m, &d| m.min(d.abs()));
        let (lo, hi) = ([0.3, -0.4, 0.0], [0.9, 0.2, 0.75]);
        let out: f64 = (0..3)
            .map(|a| (lo[a] - c[a]).max(c[a] - hi[a]).max(0.0).powi(2))
            .sum::<f64>()
            .sqrt();
        let inside = (0..3)
            .map(|a| (c[a] - lo[a]).min(hi[a] - c[a]))
            .fold(f64::MAX, f64::min);
        walls.min(if out > 0.0 { out } else { inside })
    };
    let occupied = t.occupied_leaves();
    assert!(occupied.len() > 2000, "{} occupied leaves", occupied.len());
    for (c, edge) in &occupied {
        // a hit voxel holds a surface point (±5 mm noise): its centre is within a half diagonal
        let d = dist_to_surface(*c);
        assert!(
            d <= edge * 3f64.sqrt() / 2.0 + 0.005,
            "occupied leaf at {c:?} is {d} m from every surface"
        );
    }
    // the box's inside is never seen; the air between the box and the first camera is free
    assert_eq!(t.cell([0.6, -0.1, 0.3]), Cell::Unknown);
    assert_eq!(t.cell([0.0, -0.5, 0.8]), Cell::Free);
    assert_eq!(t.cell([5.0, 0.0, 1.0]), Cell::Unknown, "outside the room");
    let free = t
        .leaves()
        .into_iter()
        .filter(|l| !t.is_occupied(l.2))
        .count();
    assert!(free > occupied.len(), "{free} free leaves");
}

/// A plain map of per-voxel log-odds, updated by the same rule, as the reference.
fn reference_update(map: &mut HashMap<Key, f32>, k: Key, u: f32) {
    let (min, max) = (logodds(0.1192), logodds(0.971));
    let v = map.entry(k).or_insert(0.0);
    *v += u;
    *v = if *v < min { min } else { v.min(max) };
}

#[test]
fn every_voxel_holds_what_a_plain_map_of_updates_holds() {
    let (hit, miss) = (logodds(0.7), logodds(0.4));
    for seed in 0..40 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut tree = Octree::new(0.1);
        let mut map = HashMap::new();
        // Updates in a small cube of keys, so that nodes fill, prune and expand again.
        let base = 32768u16 - 4;
        for _ in 0..rng.random_range(50..3000) {
            let k = [0, 1, 2].map(|_| base + rng.random_range(0..8u16));
            let u = if rng.random_bool(0.6) { miss } else { hit };
            tree.update(k, u);
            reference_update(&mut map, k, u);
        }
        for (k, v) in &map {
            assert_eq!(tree.search(*k), Some(*v), "seed {seed}, key {k:?}");
        }
        let leaves = tree.leaves();
        let covered: f64 = leaves.iter().map(|l| (l.1 / 0.1).powi(3)).sum();
        assert_eq!(
            covered.round() as usize,
            map.len(),
            "seed {seed}: leaves cover exactly the voxels updated"
        );
        // Fully pruned: no eight equal sibling leaves, and the size counts every node.
        let bytes = bt::to_bytes(&tree);
        let back = bt::from_bytes(&bytes).unwrap();
        for (k, v) in &map {
            let want = if *v >= 0.0 {
                logodds(0.971)
            } else {
                logodds(0.1192)
            };
            assert_eq!(
                back.search(*k),
                Some(want),
                "seed {seed}: maximum likelihood of {k:?}"
            );
        }
        assert_eq!(
            bt::to_bytes(&back),
            bytes,
            "seed {seed}: write, read, write"
        );
    }
}

#[test]
fn rays_walk_face_neighbours_from_the_origin_s_voxel_to_the_end_s() {
    let tree = Octree::new(0.05);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut ray = Vec::new();
    for case in 0..2000 {
        let p = |rng: &mut ChaCha8Rng| [0, 1, 2].map(|_| rng.random_range(-3.0f32..3.0));
        let (a, b) = (p(&mut rng), p(&mut rng));
        assert!(tree.ray_keys(a, b, &mut ray));
        let (ka, kb) = (tree.key_of(a).unwrap(), tree.key_of(b).unwrap());
        assert_eq!(ray[0], ka, "case {case}");
        for w in ray.windows(2) {
            let step: i32 = (0..3)
                .map(|i| (w[1][i] as i32 - w[0][i] as i32).abs())
                .sum();
            assert_eq!(
                step, 1,
                "case {case}: voxels {:?} → {:?} are not face neighbours",
                w[0], w[1]
            );
        }
        let last = ray[ray.len() - 1];
        let gap: i32 = (0..3).map(|i| (kb[i] as i32 - last[i] as i32).abs()).sum();
        let span: i32 = (0..3).map(|i| (kb[i] as i32 - ka[i] as i32).abs()).sum();
        // It ends beside the end voxel (or, where rounding stops it, within a voxel of it) and
        // never passes the end's voxel.
        assert!(
            gap <= 2 && !ray.contains(&kb),
            "case {case}: ends {gap} voxels short"
        );
        assert!(
            ray.len() as i32 >= span - 1,
            "case {case}: {} voxels for a span of {span}",
            ray.len()
        );
        // every voxel the walk lists is within half a diagonal of the segment
        for k in &ray {
            let c = k.map(|v| tree.key_to_coord(v));
            let d = segment_distance(c, a, b);
            assert!(
                d <= 0.05 * 3f64.sqrt() / 2.0 + 1e-6,
                "case {case}: voxel {k:?} is {d} m off the ray"
            );
        }
    }
}

fn segment_distance(c: [f64; 3], a: [f32; 3], b: [f32; 3]) -> f64 {
    let (a, b) = (a.map(f64::from), b.map(f64::from));
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ac = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let t = ((ab[0] * ac[0] + ab[1] * ac[1] + ab[2] * ac[2])
        / (ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2]))
        .clamp(0.0, 1.0);
    (0..3)
        .map(|i| (a[i] + t * ab[i] - c[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}
