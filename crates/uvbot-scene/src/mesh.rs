//! Loading triangle meshes from OBJ (`tobj`), STL (`stl_io`) and PLY
//! (`ply-rs-bw`) files.

use std::path::Path;

use uvbot_core::Point3;

/// Vertices and triangles of a loaded mesh, in the file's coordinates.
#[derive(Debug, Clone, Default)]
pub struct RawMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// The file's named parts in order: an OBJ's objects and groups
    /// (`o`, `g`), each a name and its run of triangles; empty for STL and
    /// PLY, which have none.
    pub parts: Vec<(String, std::ops::Range<usize>)>,
    /// An OBJ's material runs in order (`usemtl`), each the material's name
    /// and its run of triangles (faces before any `usemtl` have the name
    /// ""); empty for STL and PLY, and for an OBJ without `usemtl`.
    pub materials: Vec<(String, std::ops::Range<usize>)>,
}

/// Most triangles one mesh file may hold.
pub const MAX_TRIANGLES: usize = 5_000_000;

/// Largest mesh or cloud file read, bytes (an OBJ of the most triangles
/// takes about 600 MB).
pub const MAX_MESH_BYTES: u64 = 1 << 30;

/// Loads a mesh, choosing the reader by extension. The error is a sentence
/// saying what is wrong with the file.
pub fn load_mesh(path: &Path) -> Result<RawMesh, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if path.is_dir() {
        return Err("is a folder; expected a mesh file".into());
    }
    let bytes =
        uvbot_core::read_regular_file(path, MAX_MESH_BYTES).map_err(|e| crate::io_message(&e))?;
    load_mesh_bytes(&bytes, &ext)
}

/// Reads a mesh from the bytes of a file with extension `ext` (`obj`,
/// `stl` or `ply`, any case). Materials of an OBJ are not read.
pub fn load_mesh_bytes(bytes: &[u8], ext: &str) -> Result<RawMesh, String> {
    let ext = ext.to_ascii_lowercase();
    fn as_kind(kind: &'static str) -> impl Fn(String) -> String {
        move |e| format!("not a readable {kind} file: {e}")
    }
    let mesh = match ext.as_str() {
        "obj" => load_obj(bytes).map_err(as_kind("OBJ"))?,
        "stl" => load_stl(bytes).map_err(as_kind("STL"))?,
        "ply" => load_ply(bytes).map_err(as_kind("PLY"))?,
        other => {
            return Err(format!(
                "unsupported mesh extension `.{other}` (expected .obj, .stl or .ply)"
            ))
        }
    };
    if mesh.triangles.len() > MAX_TRIANGLES {
        return Err(format!(
            "{} triangles; at most {MAX_TRIANGLES} are read",
            mesh.triangles.len()
        ));
    }
    if mesh.triangles.is_empty() {
        return Err("the mesh has no triangles".into());
    }
    let n = mesh.vertices.len() as u32;
    if let Some(t) = mesh.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
        return Err(format!("a triangle {t:?} indexes past the {n} vertices"));
    }
    if let Some(v) = mesh
        .vertices
        .iter()
        .find(|v| !v.iter().all(|c| c.is_finite()))
    {
        return Err(format!("a vertex is not finite: {v}"));
    }
    Ok(mesh)
}

fn load_obj(bytes: &[u8]) -> Result<RawMesh, String> {
    let mut reader = std::io::Cursor::new(bytes);
    let (models, _) = tobj::load_obj_buf(&mut reader, &tobj::GPU_LOAD_OPTIONS, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| e.to_string())?;
    let mut out = RawMesh::default();
    for m in models {
        let base = out.vertices.len() as u32;
        let first = out.triangles.len();
        out.vertices.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|c| Point3::new(c[0] as f64, c[1] as f64, c[2] as f64)),
        );
        out.triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|c| [base + c[0], base + c[1], base + c[2]]),
        );
        out.parts.push((m.name, first..out.triangles.len()));
    }
    out.materials = material_runs(bytes, out.triangles.len())?;
    Ok(out)
}

/// The runs of triangles by the `usemtl` in force at each face, read from
/// the OBJ's text (tobj gives material ids only when the `.mtl` file
/// loads, and no names without it). A face of n corners is n − 2
/// triangles, in file order, as tobj triangulates; the count must agree
/// with tobj's.
fn material_runs(
    bytes: &[u8],
    triangles: usize,
) -> Result<Vec<(String, std::ops::Range<usize>)>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut runs: Vec<(String, std::ops::Range<usize>)> = Vec::new();
    let (mut current, mut seen, mut n) = (String::new(), false, 0usize);
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("usemtl") => {
                current = words.collect::<Vec<_>>().join(" ");
                seen = true;
            }
            Some("f") => {
                let k = words.count().saturating_sub(2);
                match runs.last_mut() {
                    Some((name, r)) if *name == current => r.end += k,
                    _ => runs.push((current.clone(), n..n + k)),
                }
                n += k;
            }
            _ => {}
        }
    }
    if !seen {
        return Ok(Vec::new());
    }
    if n != triangles {
        return Err(format!(
            "its faces make {n} triangles by `usemtl` but {triangles} as read; \
             cannot tell the materials apart"
        ));
    }
    Ok(runs)
}

fn load_stl(bytes: &[u8]) -> Result<RawMesh, String> {
    let mut f = std::io::Cursor::new(bytes);
    let stl = stl_io::read_stl(&mut f).map_err(|e| e.to_string())?;
    Ok(RawMesh {
        vertices: stl
            .vertices
            .iter()
            .map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64))
            .collect(),
        triangles: stl
            .faces
            .iter()
            .map(|f| {
                [
                    f.vertices[0] as u32,
                    f.vertices[1] as u32,
                    f.vertices[2] as u32,
                ]
            })
            .collect(),
        parts: Vec::new(),
        materials: Vec::new(),
    })
}

/// Vertex indices of PLY face `face`, refusing negative ones.
fn non_negative<T: Copy + Into<i64>>(face: usize, l: &[T]) -> Result<Vec<u32>, String> {
    l.iter()
        .map(|&x| {
            let x: i64 = x.into();
            u32::try_from(x).map_err(|_| format!("face {face} has the vertex index {x}"))
        })
        .collect()
}

/// A PLY scalar property as a number, whatever its type (`None` for lists or when absent).
pub(crate) fn ply_number(p: Option<&ply_rs_bw::ply::Property>) -> Option<f64> {
    use ply_rs_bw::ply::Property;
    match p? {
        Property::Float(v) => Some(*v as f64),
        Property::Double(v) => Some(*v),
        Property::Int(v) => Some(*v as f64),
        Property::UInt(v) => Some(*v as f64),
        Property::Short(v) => Some(*v as f64),
        Property::UShort(v) => Some(*v as f64),
        Property::Char(v) => Some(*v as f64),
        Property::UChar(v) => Some(*v as f64),
        _ => None,
    }
}

fn load_ply(bytes: &[u8]) -> Result<RawMesh, String> {
    use ply_rs_bw::{parser::Parser, ply::Property};
    let mut reader = std::io::Cursor::new(bytes);
    let parser = Parser::<ply_rs_bw::ply::DefaultElement>::new();
    let ply = parser.read_ply(&mut reader).map_err(|e| e.to_string())?;
    let num = ply_number;
    let mut out = RawMesh::default();
    for (i, v) in ply.payload.get("vertex").into_iter().flatten().enumerate() {
        let (Some(x), Some(y), Some(z)) = (num(v.get("x")), num(v.get("y")), num(v.get("z")))
        else {
            return Err(format!("vertex {i} lacks numeric x, y, z"));
        };
        out.vertices.push(Point3::new(x, y, z));
    }
    for (i, f) in ply.payload.get("face").into_iter().flatten().enumerate() {
        let idx: Vec<u32> = match f.get("vertex_indices").or_else(|| f.get("vertex_index")) {
            Some(Property::ListInt(l)) => non_negative(i, l)?,
            Some(Property::ListUInt(l)) => l.clone(),
            Some(Property::ListUChar(l)) => l.iter().map(|&x| x as u32).collect(),
            Some(Property::ListUShort(l)) => l.iter().map(|&x| x as u32).collect(),
            Some(Property::ListShort(l)) => non_negative(i, l)?,
            _ => return Err(format!("face {i} lacks a vertex_indices list")),
        };
        if idx.len() < 3 {
            return Err(format!("face {i} has {} vertices", idx.len()));
        }
        // fan triangulation of a convex polygon face
        for k in 1..idx.len() - 1 {
            out.triangles.push([idx[0], idx[k], idx[k + 1]]);
        }
    }
    Ok(out)
}
