//! What `uvbot perceive` writes: `detections.json` (per frame), `objects.json` (instances, the
//! floor height, the octree's size, the clouds), `octree.bt` (OctoMap's format),
//! `instance-<id>-<class>.ply` per hotspot instance, `map.pgm`/`map.yaml` (the floor map, ROS
//! `map_server` format) and `hotspots.pgm`/`hotspots.yaml` (the hotspot layer on the same
//! grid: black where a hotspot instance stands, white elsewhere; which one is in `objects.json`),
//! and `scene.toml`, a scene `uvbot plan` reads ([`scene_toml`]).

use std::path::{Path, PathBuf};

use crate::cloud::CloudPoint;
use crate::perceive::Perception;
use crate::PerceptionError;

fn io(path: &Path, e: impl std::fmt::Display) -> PerceptionError {
    PerceptionError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), PerceptionError> {
    uvbot_core::write_atomic(path, bytes).map_err(|e| io(path, e))
}

/// The PLY file of an instance.
pub fn ply_name(id: usize, class: &str) -> String {
    format!("instance-{id}-{}.ply", class.replace(' ', "_"))
}

/// Writes everything into `dir`; the files written, in order.
pub fn write_all(
    p: &Perception,
    dir: &Path,
    model: &Path,
) -> Result<Vec<PathBuf>, PerceptionError> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut files = Vec::new();
    let json = |v: &serde_json::Value| serde_json::to_vec_pretty(v).unwrap_or_default();
    let det = dir.join("detections.json");
    write(
        &det,
        &json(&serde_json::json!({ "model": model, "frames": p.frames })),
    )?;
    files.push(det);
    let mut clouds = Vec::new();
    for c in &p.clouds {
        let inst = &p.instances[c.instance - 1];
        let name = ply_name(inst.id, &inst.class);
        let path = dir.join(&name);
        let comment = format!(
            "uvbot perceive: instance {} ({}), seen in {} frames",
            inst.id, inst.class, inst.frames_seen
        );
        crate::cloud::write_ply(&path, &c.points, inst.hotspot, inst.id as i32, &comment)
            .map_err(|e| io(&path, e))?;
        files.push(path);
        let area: f64 = c.points.iter().map(|q| q.area_m2).sum();
        clouds.push(serde_json::json!({
            "instance": inst.id, "file": name, "points": c.points.len(),
            "outliers_removed": c.outliers_removed, "area_m2": area, "top": c.top,
        }));
    }
    let bt_bytes = uvbot_map::bt::to_bytes(&p.octree);
    let in_file =
        uvbot_map::bt::from_bytes(&bt_bytes).map_err(|e| io(&dir.join("octree.bt"), e))?;
    let leaves = in_file.leaves();
    let occupied = leaves.iter().filter(|l| in_file.is_occupied(l.2)).count();
    let objects = serde_json::json!({
        "instances": p.instances,
        "floor_z_m": p.floor_z_m,
        "octree": {
            "file": "octree.bt", "resolution_m": p.octree.resolution_m(), "nodes": in_file.size(),
            "leaves": leaves.len(), "occupied_leaves": occupied, "nodes_before_max_likelihood": p.octree.size(),
            "points_inserted": p.inserted.0, "insert_s": p.inserted.1,
        },
        "clouds": clouds,
        "maps": { "floor": "map.yaml", "hotspots": "hotspots.yaml" },
    });
    let bt = dir.join("octree.bt");
    write(&bt, &bt_bytes)?;
    files.push(bt);
    let obj = dir.join("objects.json");
    write(&obj, &json(&objects))?;
    files.push(obj);
    for (map, stem) in [(&p.map, "map"), (&p.hotspot_layer, "hotspots")] {
        let yaml = uvbot_map::ros::write(map, dir, stem).map_err(|e| io(&dir.join(stem), e))?;
        files.push(yaml);
    }
    let (toml, rest) = scene_toml(
        p,
        dir.file_name()
            .map_or("perceived".into(), |n| n.to_string_lossy().into_owned()),
    );
    let rest_path = dir.join("rest.ply");
    crate::cloud::write_ply(
        &rest_path,
        &rest,
        false,
        0,
        "uvbot perceive: occupied voxels outside the hotspot instances (occluders)",
    )
    .map_err(|e| io(&rest_path, e))?;
    files.push(rest_path);
    let scene = dir.join("scene.toml");
    write(&scene, toml.as_bytes())?;
    files.push(scene);
    Ok(files)
}

/// The perceived room as a scene: its floor the rectangle the floor map knows (free or
/// occupied cells), its height 0.3 m over the highest occupied voxel (at least 2.5 m); one
/// `cloud` object per hotspot instance (its PLY); every other occupied voxel above the floor
/// inside the room, one cloud object `rest` that only occludes (`target = false`) and whose
/// points `rest.ply` holds. The PLYs are in the sequence's frame; each object's `position_m`
/// lowers it by the floor height, so that the scene's floor is z = 0. Returns the TOML and the
/// rest's points.
pub fn scene_toml(p: &Perception, name: String) -> (String, Vec<CloudPoint>) {
    let floor = p.floor_z_m.unwrap_or(0.0);
    let m = &p.map;
    let known: Vec<(usize, usize)> = (0..m.height)
        .flat_map(|j| (0..m.width).map(move |i| (i, j)))
        .filter(|&(i, j)| m.get(i, j) != uvbot_map::Occupancy::Unknown)
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &(i, j) in &known {
        let c = m.center(i, j);
        for a in 0..2 {
            lo[a] = lo[a].min(c[a] - m.resolution_m / 2.0);
            hi[a] = hi[a].max(c[a] + m.resolution_m / 2.0);
        }
    }
    let res = p.octree.resolution_m();
    let occupied = p.octree.occupied_leaves();
    let top = occupied
        .iter()
        .map(|l| l.0[2] + l.1 / 2.0)
        .fold(0.0, f64::max)
        - floor;
    let height = (top + 0.3).max(2.5);
    let in_room = |c: &[f64; 3]| {
        (lo[0] + res..hi[0] - res).contains(&c[0])
            && (lo[1] + res..hi[1] - res).contains(&c[1])
            && c[2] - floor > 2.0 * res
            && c[2] - floor < height - res
    };
    let in_instance = |c: &[f64; 3]| {
        p.clouds.iter().any(|cl| {
            let [b0, b1] = p.instances[cl.instance - 1].box_m;
            (0..3).all(|a| c[a] >= b0[a] - 0.05 && c[a] <= b1[a] + 0.05)
        })
    };
    let rest: Vec<CloudPoint> = occupied
        .iter()
        .filter(|(c, e)| *e <= res * 1.01 && in_room(c) && !in_instance(c))
        .map(|(c, _)| CloudPoint {
            position_m: nalgebra::Vector3::new(c[0], c[1], c[2]),
            normal: nalgebra::Vector3::z(),
            area_m2: res * res,
        })
        .collect();
    let mut t = format!(
        "# Perceived by `uvbot perceive`: the floor is the rectangle the map knows, every height is\n\
         # above the perceived floor (z {floor:.3} m in the sequence's frame), objects are clouds.\n\
         name = \"{name}\"\n\n[room]\nfloor_polygon_m = [[{:.3}, {:.3}], [{:.3}, {:.3}], [{:.3}, {:.3}], [{:.3}, {:.3}]]\nheight_m = {height:.2}\n",
        lo[0], lo[1], hi[0], lo[1], hi[0], hi[1], lo[0], hi[1]
    );
    for c in &p.clouds {
        let i = &p.instances[c.instance - 1];
        if c.points.is_empty() {
            continue;
        }
        t += &format!(
            "\n[[objects]]\nid = \"{}-{}\"\nclass = \"{}\"\nhotspot = {}\nposition_m = [0, 0, {:.4}]\ngeometry = {{ type = \"cloud\", file = \"{}\", voxel_m = {res} }}\n",
            i.scene_class, i.id, i.scene_class, i.hotspot, -floor, ply_name(i.id, &i.class)
        );
    }
    if !rest.is_empty() {
        t += &format!(
            "\n[[objects]]\nid = \"rest\"\nclass = \"occluder\"\ntarget = false\nposition_m = [0, 0, {:.4}]\ngeometry = {{ type = \"cloud\", file = \"rest.ply\", voxel_m = {res} }}\n",
            -floor
        );
    }
    (t, rest)
}
