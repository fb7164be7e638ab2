//! Reading a scene: TOML into the file structs, then every field and the
//! whole scene checked (file, line and field in every error), units turned
//! into SI, shapes into world-space triangles, and the ray-cast BVH built.

use std::path::{Path, PathBuf};

use uvbot_core::{Isometry3, Point3, Pose2, UnitVector3, Vector3};

use crate::format::{CardFile, GeometryFile, LampFile, ObjectFile, RoomFile, SceneFile};
use crate::locate::{line_of, locate, FieldPath};
use crate::mesh::load_mesh;
use crate::scene::{
    box_triangles, cylinder_triangles, point_in_polygon, triangle_area, Card, Lamp, Object, Scene,
    Shape, CYLINDER_SIDES,
};
use crate::settings::{bounded_work, robot, standards};
use crate::SceneError;

/// A number as a user reads it: `1e308`, not 309 digits.
pub(crate) fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

pub(crate) struct Checker<'a> {
    pub(crate) file: &'a str,
    pub(crate) source: &'a str,
}

impl Checker<'_> {
    pub(crate) fn invalid(
        &self,
        path: FieldPath,
        expected: &str,
        value: impl std::fmt::Display,
    ) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_string(),
            line: locate(self.source, &path),
            field: path.to_string(),
            expected: expected.to_string(),
            value: value.to_string(),
        }
    }

    /// A number in `(0, max]`.
    pub(crate) fn positive_upto(
        &self,
        path: FieldPath,
        v: f64,
        max: f64,
    ) -> Result<f64, SceneError> {
        self.within(path, v, 0.0, false, max)
    }

    /// A number in `[min, max]` (or `(min, max]` when `!closed`).
    pub(crate) fn within(
        &self,
        path: FieldPath,
        v: f64,
        min: f64,
        closed: bool,
        max: f64,
    ) -> Result<f64, SceneError> {
        let ok = v.is_finite() && (v > min || (closed && v == min)) && v <= max;
        if ok {
            Ok(v)
        } else {
            let open = if closed { "[" } else { "(" };
            Err(self.invalid(path, &format!("a number in {open}{min}, {max}]"), num(v)))
        }
    }

    pub(crate) fn finite(&self, path: FieldPath, v: f64) -> Result<f64, SceneError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.invalid(path, "a finite number", num(v)))
        }
    }

    pub(crate) fn finite3(&self, path: FieldPath, v: [f64; 3]) -> Result<Vector3, SceneError> {
        for (i, c) in v.iter().enumerate() {
            self.finite(path.clone().index(i), *c)?;
        }
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    pub(crate) fn lamp(&self, path: FieldPath, l: &LampFile) -> Result<Lamp, SceneError> {
        Ok(Lamp {
            length_m: self.positive_upto(path.clone().key("length_m"), l.length_m, 2.0)?,
            uvc_flux_w: self.positive_upto(path.key("uvc_flux_w"), l.uvc_flux_w, 1000.0)?,
        })
    }
}

/// Parses and validates a scene from TOML text. `file` names it in errors;
/// mesh paths are resolved against `base_dir`.
pub fn parse_scene(source: &str, file: &str, base_dir: &Path) -> Result<Scene, SceneError> {
    let raw: SceneFile = toml::from_str(source).map_err(|e| parse_error(source, file, &e))?;
    build(raw, source, file, base_dir)
}

/// A TOML or serde error as a [`SceneError::Parse`] with its line, column
/// and the field it is about (the parser's own messages often name neither).
fn parse_error(source: &str, file: &str, e: &toml::de::Error) -> SceneError {
    let mut message = e.message().trim().to_string();
    let (mut line, mut column) = (None, None);
    if let Some(span) = e.span() {
        line = Some(line_of(source, span.start));
        let line_start = source[..span.start].rfind('\n').map_or(0, |i| i + 1);
        column = Some(span.start - line_start + 1);
        let written = source.get(span.clone()).unwrap_or("").trim();
        if message.starts_with("duplicate key") {
            message = format!("duplicate key `{written}`: each key may be given once");
        } else if let Some(path) = crate::locate::path_at(source, span.start) {
            let geometry = path.0.last() == Some(&crate::locate::Step::Key("geometry".into()));
            if message.contains("internally tagged enum")
                || (geometry && message.contains("missing field `type`"))
            {
                message = "a geometry needs `type = \"box\"`, `\"cylinder\"` or `\"mesh\"`".into();
            }
            message = format!("field `{path}`: {message}");
        }
    }
    SceneError::Parse {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// Reads a scene file from disk.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let io = |message: String| SceneError::Io {
        file: path.display().to_string(),
        message,
    };
    if path.is_dir() {
        return Err(io("is a folder; expected a scene file (.toml)".into()));
    }
    // a scene file is text of a few hundred kB at most; 64 MiB bounds a mistake
    let bytes =
        uvbot_core::read_regular_file(path, 64 << 20).map_err(|e| io(crate::io_message(&e)))?;
    let base = path.parent().unwrap_or(Path::new("."));
    parse_scene_bytes(&bytes, &path.display().to_string(), base)
}

/// [`parse_scene`] on raw bytes: text that is not UTF-8 is an error naming
/// the line of the first bad byte.
pub fn parse_scene_bytes(bytes: &[u8], file: &str, base_dir: &Path) -> Result<Scene, SceneError> {
    let source = std::str::from_utf8(bytes).map_err(|e| {
        let good = e.valid_up_to();
        let text = String::from_utf8_lossy(&bytes[..good]);
        SceneError::Parse {
            file: file.to_string(),
            line: Some(line_of(&text, good)),
            column: Some(good - text.rfind('\n').map_or(0, |i| i + 1) + 1),
            message: format!("byte {good} is not valid UTF-8; a scene file must be UTF-8 text"),
        }
    })?;
    parse_scene(source, file, base_dir)
}

/// The room shell: floor polygon (made counter-clockwise), height, start pose.
/// Floor polygon (counter-clockwise), height, start pose.
type Shell = (Vec<[f64; 2]>, f64, Option<Pose2>);

fn room(
    c: &Checker,
    r: &RoomFile,
    derived: Option<&crate::room_mesh::DerivedRoom>,
) -> Result<Shell, SceneError> {
    let root = FieldPath::default;
    // the field a derived polygon is blamed on is the mesh's
    let (given, poly_path) = match derived {
        Some(d) if r.floor_polygon_m.is_empty() => (
            &d.floor_polygon_m,
            root().key("room").key("mesh").key("file"),
        ),
        _ => (
            &r.floor_polygon_m,
            root().key("room").key("floor_polygon_m"),
        ),
    };
    if given.len() < 3 {
        return Err(c.invalid(
            poly_path,
            "at least 3 corners (or a room mesh, `[room.mesh]`, to derive them from)",
            given.len(),
        ));
    }
    for (i, p) in given.iter().enumerate() {
        for (k, v) in p.iter().enumerate() {
            c.finite(poly_path.clone().index(i).index(k), *v)?;
        }
    }
    crate::checks::floor(c, poly_path.clone(), given)?;
    let mut floor = given.clone();
    let area2: f64 = (0..floor.len())
        .map(|i| {
            let [x0, y0] = floor[i];
            let [x1, y1] = floor[(i + 1) % floor.len()];
            x0 * y1 - x1 * y0
        })
        .sum();
    if area2.abs() < 1e-6 {
        return Err(c.invalid(poly_path, "a polygon with non-zero area", "zero area"));
    }
    if area2 < 0.0 {
        floor.reverse(); // same polygon, counter-clockwise inside
    }
    let height_m =
        match (r.height_m, derived) {
            (Some(h), _) => c.positive_upto(root().key("room").key("height_m"), h, 20.0)?,
            (None, Some(d)) => {
                c.positive_upto(root().key("room").key("mesh").key("file"), d.height_m, 20.0)?
            }
            (None, None) => return Err(c.invalid(
                root().key("room").key("height_m"),
                "a ceiling height in (0, 20] m (or a room mesh, `[room.mesh]`, to derive it from)",
                "none",
            )),
        };
    let start_pose = match r.start_pose {
        None => None,
        Some(sp) => {
            let path = root().key("room").key("start_pose");
            let x = c.finite(path.clone().key("position_m").index(0), sp.position_m[0])?;
            let y = c.finite(path.clone().key("position_m").index(1), sp.position_m[1])?;
            let yaw = c.finite(path.clone().key("yaw_deg"), sp.yaw_deg)?;
            if !point_in_polygon(&floor, x, y) {
                return Err(c.invalid(
                    path.key("position_m"),
                    "a point on the floor polygon",
                    format!("[{x}, {y}]"),
                ));
            }
            Some(Pose2::new(x, y, yaw.to_radians()))
        }
    };

    Ok((floor, height_m, start_pose))
}

/// One object: its pose, shape and world-space triangles, inside the room.
fn object(
    c: &Checker,
    i: usize,
    o: &ObjectFile,
    objects: &[Object],
    hotspot_classes: &[String],
    base_dir: &Path,
) -> Result<Object, SceneError> {
    let root = FieldPath::default;
    let path = root().key("objects").index(i);
    if o.id.trim().is_empty() {
        return Err(c.invalid(path.key("id"), "a non-empty id", "\"\""));
    }
    if objects.iter().any(|p| p.id == o.id) {
        return Err(c.invalid(path.key("id"), "an id not used by another object", &o.id));
    }
    let pos = c.finite3(path.clone().key("position_m"), o.position_m)?;
    let yaw = c
        .finite(path.clone().key("yaw_deg"), o.yaw_deg)?
        .to_radians();
    let world_from_object = Isometry3::new(pos, Vector3::z() * yaw);
    let gpath = path.clone().key("geometry");
    let (shape, local): (Shape, Vec<[Point3; 3]>) = match &o.geometry {
        GeometryFile::Box { size_m } => {
            let mut s = Vector3::zeros();
            for k in 0..3 {
                s[k] = c.positive_upto(gpath.clone().key("size_m").index(k), size_m[k], 100.0)?;
            }
            (Shape::Box { size_m: s }, box_triangles(&s))
        }
        GeometryFile::Cylinder { radius_m, height_m } => {
            let r = c.positive_upto(gpath.clone().key("radius_m"), *radius_m, 50.0)?;
            let h = c.positive_upto(gpath.clone().key("height_m"), *height_m, 20.0)?;
            (
                Shape::Cylinder {
                    radius_m: r,
                    height_m: h,
                },
                cylinder_triangles(r, h, CYLINDER_SIDES),
            )
        }
        GeometryFile::Mesh {
            file: mesh_file,
            scale,
        } => mesh_geometry(c, &gpath, &base_dir.join(mesh_file), *scale)?,
        GeometryFile::Cloud {
            file: cloud_file,
            voxel_m,
        } => {
            let at = GeometryAt {
                c,
                path: &path,
                yaw_deg: o.yaw_deg,
                yaw_rad: yaw,
                pose: &world_from_object,
            };
            cloud_geometry(&at, &base_dir.join(cloud_file), *voxel_m)?
        }
    };
    let triangles = local
        .iter()
        .map(|t| t.map(|v| world_from_object * v))
        .collect();
    let hotspot = o
        .hotspot
        .unwrap_or_else(|| hotspot_classes.iter().any(|h| h == &o.class));
    Ok(Object::new(
        o.id.clone(),
        o.class.clone(),
        hotspot,
        o.target,
        world_from_object,
        shape,
        triangles,
    ))
}

/// A mesh object's triangles at `scale` (degenerate ones dropped) in its
/// own frame; an error if none is left.
fn mesh_geometry(
    c: &Checker,
    gpath: &FieldPath,
    full: &Path,
    scale: f64,
) -> Result<(Shape, Vec<[Point3; 3]>), SceneError> {
    let scale = c.positive_upto(gpath.clone().key("scale"), scale, 1e6)?;
    let mesh = load_mesh(full).map_err(|r| file_error(c, gpath, full, r))?;
    let tris = mesh
        .triangles
        .iter()
        .map(|t| t.map(|k| Point3::from(mesh.vertices[k as usize].coords * scale)))
        .filter(|t| triangle_area(t) > 0.0)
        .collect::<Vec<_>>();
    if tris.is_empty() {
        return Err(c.invalid(
            gpath.clone().key("file"),
            "a mesh with at least one triangle of non-zero area",
            format!(
                "{}: all {} triangles have zero area at scale {scale}",
                full.display(),
                mesh.triangles.len()
            ),
        ));
    }
    Ok((
        Shape::Mesh {
            file: full.to_path_buf(),
        },
        tris,
    ))
}

/// Where a cloud object is: its field path, its yaw as given, its pose.
struct GeometryAt<'a> {
    c: &'a Checker<'a>,
    path: &'a FieldPath,
    yaw_deg: f64,
    yaw_rad: f64,
    pose: &'a Isometry3,
}

/// A cloud object's solid (voxels of `voxel_m`) and its triangles in its
/// own frame; its points are in room coordinates, so its yaw must be 0.
fn cloud_geometry(
    at: &GeometryAt,
    full: &Path,
    voxel_m: f64,
) -> Result<(Shape, Vec<[Point3; 3]>), SceneError> {
    let (c, path, world_from_object) = (at.c, at.path, at.pose);
    let gpath = path.clone().key("geometry");
    let pos = world_from_object.translation.vector;
    let voxel_m = c.positive_upto(gpath.clone().key("voxel_m"), voxel_m, 0.5)?;
    if at.yaw_rad != 0.0 {
        return Err(c.invalid(
            path.clone().key("yaw_deg"),
            "0: a cloud's points are in room coordinates (position_m may shift them)",
            format!("{}", at.yaw_deg),
        ));
    }
    let points = crate::cloud::load_cloud(full).map_err(|r| file_error(c, &gpath, full, r))?;
    let shifted: Vec<_> = points.iter().map(|&(p, n, a)| (p + pos, n, a)).collect();
    let (shape, world) = cloud_shape(full.to_path_buf(), &shifted, voxel_m);
    // its triangles are already in the world: undo the pose applied below
    let local = world
        .iter()
        .map(|t| t.map(|v| world_from_object.inverse_transform_point(&v)))
        .collect();
    Ok((shape, local))
}

/// The dosimeter cards, each on its own object.
fn cards(c: &Checker, raw: &[CardFile], objects: &[Object]) -> Result<Vec<Card>, SceneError> {
    let root = FieldPath::default;
    let mut cards: Vec<Card> = Vec::with_capacity(raw.len());
    for (i, k) in raw.iter().enumerate() {
        let path = root().key("cards").index(i);
        if cards.iter().any(|p| p.id == k.id) {
            return Err(c.invalid(path.key("id"), "an id not used by another card", &k.id));
        }
        let pos = c.finite3(path.clone().key("position_m"), k.position_m)?;
        let n = c.finite3(path.clone().key("normal"), k.normal)?;
        // scaled by its largest component first: a normal of huge finite
        // components (whose length overflows) keeps its direction
        let scale = n.amax();
        let n = if scale > 0.0 { n / scale } else { n };
        if scale * n.norm() < 1e-6 {
            return Err(c.invalid(
                path.key("normal"),
                "a normal of length ≥ 1e-6 (it is normalised on load)",
                format!("{:?}", k.normal),
            ));
        }
        let Some(object) = objects.iter().position(|o| o.id == k.object) else {
            return Err(c.invalid(
                path.key("object"),
                "the id of an object in this scene",
                &k.object,
            ));
        };
        crate::checks::card_on_object(c, path.clone(), &k.id, &Point3::from(pos), object, objects)?;
        cards.push(Card {
            id: k.id.clone(),
            position_m: Point3::from(pos),
            normal: UnitVector3::new_normalize(n),
            object,
            reading_point_m: objects[object].closest_surface_point(&Point3::from(pos)),
        });
    }

    Ok(cards)
}

fn build(raw: SceneFile, source: &str, file: &str, base_dir: &Path) -> Result<Scene, SceneError> {
    let c = Checker { file, source };
    let root = FieldPath::default;

    let derived = match &raw.room.mesh {
        Some(m) => Some(crate::room_mesh::derive(&c, m, base_dir)?),
        None => None,
    };
    let (floor, height_m, start_pose) = room(&c, &raw.room, derived.as_ref())?;
    let mut objects: Vec<Object> = Vec::with_capacity(raw.objects.len());
    let mut room_mesh = None;
    let mut clipped = Vec::new();
    let fit = |path, obj, clipped: &mut Vec<_>| {
        crate::checks::fit_to_room(&c, path, obj, &floor, height_m, clipped)
    };
    if let (Some(m), Some(mut d)) = (&raw.room.mesh, derived) {
        let parts = std::mem::take(&mut d.parts);
        for obj in crate::room_mesh::objects(&c, m, parts, &raw.risk.hotspot_classes)? {
            let path = root().key("room").key("mesh").key("file");
            objects.push(fit(path, obj, &mut clipped)?);
        }
        d.report.height_m = height_m;
        if !raw.room.floor_polygon_m.is_empty() {
            d.report.floor_corners = 0;
        }
        room_mesh = Some(d.report);
    }
    for (i, o) in raw.objects.iter().enumerate() {
        let obj = object(&c, i, o, &objects, &raw.risk.hotspot_classes, base_dir)?;
        let path = root().key("objects").index(i);
        objects.push(fit(path, obj, &mut clipped)?);
    }
    let cards = cards(&c, &raw.cards, &objects)?;
    let people = crate::people::people(&c, &raw.people, &floor)?;

    let robot = robot(&c, &raw.robot, height_m)?;
    let standards = standards(&c, &raw.dose)?;
    let points_per_m2 = c.positive_upto(
        root().key("sampling").key("points_per_m2"),
        raw.sampling.points_per_m2,
        1e6,
    )?;
    bounded_work(&c, &objects, &robot, points_per_m2)?;

    let bvh =
        crate::scene::ray_mesh(&objects, &floor, height_m).map_err(|message| SceneError::Io {
            file: file.to_string(),
            message,
        })?;

    Ok(Scene {
        name: raw.name,
        source: file.to_string(),
        floor_polygon_m: floor,
        height_m,
        objects,
        cards,
        robot,
        standards,
        points_per_m2,
        seed: raw.sampling.seed,
        start_pose,
        people,
        room_mesh,
        clipped,
        bvh,
    })
}

/// A cloud's shape: its voxels, their boundary faces, and its samples stepped out of them.
fn cloud_shape(
    file: PathBuf,
    points: &[(Point3, Vector3, f64)],
    voxel_m: f64,
) -> (Shape, Vec<[Point3; 3]>) {
    let positions: Vec<Point3> = points.iter().map(|p| p.0).collect();
    let voxels = crate::cloud::Voxels::of(&positions, voxel_m);
    let samples = points
        .iter()
        .map(|&(p, n, area_m2)| {
            let normal = UnitVector3::new_normalize(n);
            let position_m = voxels.step_out(&p, &normal).unwrap_or(p);
            crate::cloud::CloudSample {
                position_m,
                normal,
                area_m2,
            }
        })
        .collect();
    let tris = voxels.boundary_triangles();
    let shape = Shape::Cloud {
        file,
        samples: std::sync::Arc::new(samples),
        voxels: std::sync::Arc::new(voxels),
    };
    (shape, tris)
}

/// A geometry file (mesh or cloud) that could not be read, named with the field that names it.
fn file_error(c: &Checker, gpath: &FieldPath, full: &Path, reason: String) -> SceneError {
    SceneError::Mesh {
        file: c.file.to_string(),
        line: locate(c.source, &gpath.clone().key("file")),
        field: gpath.clone().key("file").to_string(),
        mesh_file: full.display().to_string(),
        reason,
    }
}
