//! Finds the line of a field in the TOML source, so that a validation error
//! can say where the offending value was written.

use toml::de::{DeTable, DeValue};

/// One step of a path into the document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// A dotted path such as `objects[2].geometry.size_m[1]`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FieldPath(pub Vec<Step>);

impl FieldPath {
    /// Appends a key.
    pub fn key(mut self, k: &str) -> Self {
        self.0.push(Step::Key(k.to_string()));
        self
    }
    /// Appends an index.
    pub fn index(mut self, i: usize) -> Self {
        self.0.push(Step::Index(i));
        self
    }
}

impl std::fmt::Display for FieldPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (n, s) in self.0.iter().enumerate() {
            match s {
                Step::Key(k) if n == 0 => write!(f, "{k}")?,
                Step::Key(k) => write!(f, ".{k}")?,
                Step::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

/// 1-based line of byte `offset` in `source`.
pub fn line_of(source: &str, offset: usize) -> usize {
    source.as_bytes()[..offset.min(source.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// 1-based line where the value at `path` is written, or of its deepest
/// existing parent; `None` when the document does not parse.
pub fn locate(source: &str, path: &FieldPath) -> Option<usize> {
    let root = DeTable::parse(source).ok()?;
    let mut table: &DeTable = root.get_ref();
    let mut best = None;
    let mut current: Option<&DeValue> = None;
    for step in &path.0 {
        let next = match (step, current) {
            (Step::Key(k), None) => table.get(k.as_str()),
            (Step::Key(k), Some(DeValue::Table(t))) => {
                table = t;
                table.get(k.as_str())
            }
            (Step::Index(i), Some(DeValue::Array(a))) => a.get(*i),
            _ => None,
        };
        let Some(next) = next else { break };
        best = Some(line_of(source, next.span().start));
        current = Some(next.get_ref());
    }
    best
}

/// The path of the innermost value written at byte `offset` (a key counts
/// as its value), so that a parser error with a span can name its field;
/// `None` when the document does not parse or no value is there.
pub fn path_at(source: &str, offset: usize) -> Option<FieldPath> {
    let root = DeTable::parse(source).ok()?;
    let mut best: Option<(usize, FieldPath)> = None;
    visit_table(root.get_ref(), &FieldPath::default(), offset, &mut best);
    best.map(|(_, p)| p)
}

fn consider(
    span: std::ops::Range<usize>,
    path: &FieldPath,
    offset: usize,
    best: &mut Option<(usize, FieldPath)>,
) {
    if span.start <= offset && offset < span.end.max(span.start + 1) {
        let width = span.end - span.start;
        if best.as_ref().is_none_or(|(w, _)| width <= *w) {
            *best = Some((width, path.clone()));
        }
    }
}

fn visit_table(
    table: &DeTable,
    path: &FieldPath,
    offset: usize,
    best: &mut Option<(usize, FieldPath)>,
) {
    for (k, v) in table.iter() {
        let p = path.clone().key(k.get_ref());
        consider(k.span(), &p, offset, best);
        visit_value(v, &p, offset, best);
    }
}

fn visit_value(
    v: &toml::Spanned<DeValue>,
    path: &FieldPath,
    offset: usize,
    best: &mut Option<(usize, FieldPath)>,
) {
    consider(v.span(), path, offset, best);
    match v.get_ref() {
        DeValue::Table(t) => visit_table(t, path, offset, best),
        DeValue::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                visit_value(e, &path.clone().index(i), offset, best);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_array_fields() {
        let src = "name = \"x\"\n[room]\nheight_m = 2\n\n[[objects]]\nid = \"a\"\n\n[[objects]]\nid = \"b\"\ngeometry = { type = \"box\", size_m = [1, 2,\n -3] }\n";
        let p = FieldPath::default()
            .key("objects")
            .index(1)
            .key("geometry")
            .key("size_m")
            .index(2);
        assert_eq!(locate(src, &p), Some(11));
        assert_eq!(
            locate(src, &FieldPath::default().key("room").key("height_m")),
            Some(3)
        );
        assert_eq!(p.to_string(), "objects[1].geometry.size_m[2]");
        // a missing field falls back to its parent
        let q = FieldPath::default().key("objects").index(0).key("geometry");
        assert_eq!(locate(src, &q), Some(5)); // the `[[objects]]` header
                                              // and back: the value at an offset names its field
        let at = src.find("-3").unwrap();
        assert_eq!(
            path_at(src, at).unwrap().to_string(),
            "objects[1].geometry.size_m[2]"
        );
        let at = src.find("\"b\"").unwrap();
        assert_eq!(path_at(src, at).unwrap().to_string(), "objects[1].id");
    }
}
