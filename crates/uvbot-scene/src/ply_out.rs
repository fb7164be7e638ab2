//! Binary PLY files of one `vertex` element with named scalar columns: the
//! clouds uvbot writes (the dose on the surface points, perceived clouds).
//! Little-endian; no negative zero in the files.

use std::path::Path;

use ply_rs_bw::ply::{
    Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType,
    ScalarType,
};

/// A column's type in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `float` (f32).
    Float,
    /// `uchar`.
    UChar,
    /// `int` (i32).
    Int,
}

/// One value of a row; [`Value::Float`] is written as f32.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A float column's value.
    Float(f64),
    /// A uchar column's value.
    UChar(u8),
    /// An int column's value.
    Int(i32),
}

/// Writes `rows` (one value per column, in the columns' order and types)
/// as the `vertex` element of a binary PLY at `path` (atomically).
pub fn write_vertices(
    path: &Path,
    comment: &str,
    columns: &[(&str, Kind)],
    rows: impl IntoIterator<Item = Vec<Value>>,
) -> std::io::Result<()> {
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = Encoding::BinaryLittleEndian;
    ply.header.comments.push(comment.to_string());
    let mut vertex = ElementDef::new("vertex".to_string());
    for (name, kind) in columns {
        let t = match kind {
            Kind::Float => ScalarType::Float,
            Kind::UChar => ScalarType::UChar,
            Kind::Int => ScalarType::Int,
        };
        vertex
            .properties
            .add(PropertyDef::new(name.to_string(), PropertyType::Scalar(t)));
    }
    ply.header.elements.add(vertex);
    let mut elements = Vec::new();
    for (k, row) in rows.into_iter().enumerate() {
        if row.len() != columns.len() {
            return Err(std::io::Error::other(format!(
                "{}: row {k} has {} values for {} columns",
                path.display(),
                row.len(),
                columns.len()
            )));
        }
        let mut e = DefaultElement::new();
        for ((name, kind), v) in columns.iter().zip(row) {
            let p = match (kind, v) {
                // + 0.0: no negative zero in the files
                (Kind::Float, Value::Float(x)) => Property::Float(x as f32 + 0.0),
                (Kind::UChar, Value::UChar(x)) => Property::UChar(x),
                (Kind::Int, Value::Int(x)) => Property::Int(x),
                (kind, v) => {
                    return Err(std::io::Error::other(format!(
                        "{}: row {k}, column {name}: {v:?} in a {kind:?} column",
                        path.display()
                    )))
                }
            };
            e.insert(name.to_string(), p);
        }
        elements.push(e);
    }
    ply.payload.insert("vertex".to_string(), elements);
    ply.make_consistent()
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    let mut bytes = Vec::new();
    ply_rs_bw::writer::Writer::new().write_ply(&mut bytes, &mut ply)?;
    uvbot_core::write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn columns_are_read_back_as_written_and_a_wrong_kind_is_an_error() {
        let dir = std::env::temp_dir().join(format!("uvbot-ply-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("v.ply");
        let columns = [("x", Kind::Float), ("k", Kind::UChar), ("id", Kind::Int)];
        let rows: Vec<Vec<Value>> = (0..50)
            .map(|i| {
                vec![
                    Value::Float(if i == 0 { -0.0 } else { 0.25 * f64::from(i) }),
                    Value::UChar(i as u8),
                    Value::Int(-i),
                ]
            })
            .collect();
        write_vertices(&path, "test", &columns, rows).unwrap();
        let parser = ply_rs_bw::parser::Parser::<DefaultElement>::new();
        let ply = parser
            .read_ply(&mut std::fs::File::open(&path).unwrap())
            .unwrap();
        assert_eq!(ply.header.encoding, Encoding::BinaryLittleEndian);
        let v = &ply.payload["vertex"];
        assert_eq!(v.len(), 50);
        for (i, e) in v.iter().enumerate() {
            let want = 0.25 * i as f32;
            match e["x"] {
                Property::Float(x) => {
                    assert_eq!(x, want);
                    assert!(x.is_sign_positive(), "row {i}: negative zero");
                }
                ref p => panic!("{p:?}"),
            }
            assert_eq!(e["k"], Property::UChar(i as u8));
            assert_eq!(e["id"], Property::Int(-(i as i32)));
        }
        let bad = write_vertices(
            &path,
            "t",
            &columns,
            [vec![Value::Int(1), Value::UChar(0), Value::Int(0)]],
        );
        assert!(bad.unwrap_err().to_string().contains("column x"));
        let short = write_vertices(&path, "t", &columns, [vec![Value::Float(1.0)]]);
        assert!(short
            .unwrap_err()
            .to_string()
            .contains("1 values for 3 columns"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
