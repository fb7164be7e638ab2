//! What `uvbot perceive` writes: `detections.json` (per frame), `objects.json` (instances, the
//! floor height, the octree's size, the clouds), `octree.bt` (OctoMap's format),
//! `instance-<id>-<class>.ply` per hotspot instance, `map.pgm`/`map.yaml` (the floor map, ROS
//! `map_server` format) and `hotspots.pgm`/`hotspots.yaml` (the hotspot layer on the same
//! grid: black where a hotspot instance stands, white elsewhere; which one is in `objects.json`).

use std::path::{Path, PathBuf};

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
    Ok(files)
}
