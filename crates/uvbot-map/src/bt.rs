//! OctoMap's binary tree format (`.bt`, OctoMap 1.9 / 1.10): a text header (`# Octomap OcTree
//! binary file`, comment lines, `id OcTree`, `size N`, `res R`, `data`), then the tree depth
//! first, two bytes per inner node giving child `i`'s state in bits `2i` and `2i + 1` (children
//! 0–3 in the first byte, 4–7 in the second): `2i` alone a free leaf, `2i + 1` alone an
//! occupied leaf, both an inner node (its own two bytes follow, depth first), neither unknown.
//! Only free/occupied survive: writing first sets every node to its
//! maximum-likelihood bound and prunes, as OctoMap's `writeBinary` does.

use crate::octree::{Octree, SensorModel};

const HEADER: &str = "# Octomap OcTree binary file";

/// What can be wrong with a `.bt` file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BtError {
    /// The first line is not OctoMap's.
    #[error("not an OctoMap binary tree: the first line is not \"{HEADER}\"")]
    NotBt,
    /// A header line is malformed or a field is missing.
    #[error("header line {line}: {reason}")]
    Header {
        /// 1-based line.
        line: usize,
        /// What was expected.
        reason: String,
    },
    /// The data ended inside the tree.
    #[error("the tree data ends at byte {offset}, inside node {nodes} of the {expected} the header gives")]
    Truncated {
        /// Byte offset of the end.
        offset: usize,
        /// Nodes read so far.
        nodes: usize,
        /// Nodes the header promised.
        expected: usize,
    },
    /// The tree read has another node count than the header's.
    #[error("the header gives {expected} nodes but the data holds {found}")]
    SizeMismatch {
        /// From the header.
        expected: usize,
        /// From the data.
        found: usize,
    },
}

/// C++'s default `ostream << double` (`%g`, 6 significant digits).
fn format_g(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let exp = v.abs().log10().floor() as i32;
    let sci = format!("{v:.5e}");
    let (mantissa, e) = sci.split_once('e').unwrap_or((&sci, "0"));
    let e: i32 = e.parse().unwrap_or(exp);
    let trim = |s: &str| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if !(-4..6).contains(&e) {
        let sign = if e < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mantissa), e.abs())
    } else {
        trim(&format!("{v:.*}", (5 - e).max(0) as usize))
    }
}

/// The `.bt` bytes of a tree: a copy is set to maximum likelihood and pruned first.
pub fn to_bytes(tree: &Octree) -> Vec<u8> {
    let mut t = tree.clone();
    t.to_max_likelihood();
    t.prune();
    let mut out = format!(
        "{HEADER}\n# (feel free to add / change comments, but leave the first line as it is!)\n#\n\
         id OcTree\nsize {}\nres {}\ndata\n",
        t.size(),
        format_g(t.resolution_m())
    )
    .into_bytes();
    if let Some(root) = t.root() {
        write_node(&t, root, &mut out);
    }
    out
}

fn write_node(t: &Octree, node: u32, out: &mut Vec<u8>) {
    let mut bytes = [0u8; 2];
    for i in 0..8 {
        if let Some(c) = t.child_of(node, i) {
            let bits = if t.node_has_children(c) {
                0b11
            } else if t.is_occupied(t.node_log_odds(c)) {
                0b10 // bit 2i+1: occupied
            } else {
                0b01 // bit 2i: free
            };
            bytes[i / 4] |= bits << (2 * (i % 4));
        }
    }
    out.extend_from_slice(&bytes);
    for i in 0..8 {
        if let Some(c) = t.child_of(node, i) {
            if t.node_has_children(c) {
                write_node(t, c, out);
            }
        }
    }
}

/// Reads a `.bt` file's bytes into a tree with OctoMap's default sensor model: occupied leaves at
/// the upper clamping bound, free ones at the lower, inner nodes at their children's maximum.
pub fn from_bytes(bytes: &[u8]) -> Result<Octree, BtError> {
    let (size, res, data_start) = read_header(bytes)?;
    let mut tree = Octree::with_model(res, SensorModel::default());
    if size > 0 {
        let root = tree.new_root();
        let mut at = data_start;
        read_node(&mut tree, root, bytes, &mut at, size)?;
    }
    if tree.size() != size {
        return Err(BtError::SizeMismatch {
            expected: size,
            found: tree.size(),
        });
    }
    Ok(tree)
}

fn read_header(bytes: &[u8]) -> Result<(usize, f64, usize), BtError> {
    let mut at = 0;
    let mut line_no = 0;
    let mut next_line = |at: &mut usize| -> Option<(usize, String)> {
        let rest = bytes.get(*at..)?;
        let end = rest.iter().position(|&b| b == b'\n')?;
        let line = String::from_utf8_lossy(&rest[..end])
            .trim_end_matches('\r')
            .to_string();
        *at += end + 1;
        line_no += 1;
        Some((line_no, line))
    };
    match next_line(&mut at) {
        Some((_, l)) if l.starts_with(HEADER) => {}
        _ => return Err(BtError::NotBt),
    }
    let (mut id, mut size, mut res) = (None, None, None);
    loop {
        let Some((n, line)) = next_line(&mut at) else {
            return Err(BtError::Header {
                line: line_no + 1,
                reason: "the header ends before `data`".into(),
            });
        };
        let bad = |reason: String| BtError::Header { line: n, reason };
        let mut words = line.split_whitespace();
        match words.next() {
            None => continue,
            Some(w) if w.starts_with('#') => continue,
            Some("id") => id = words.next().map(str::to_string),
            Some("size") => {
                let v = words.next().unwrap_or("");
                size = Some(
                    v.parse::<usize>()
                        .map_err(|_| bad(format!("size `{v}` is not a node count")))?,
                );
            }
            Some("res") => {
                let v = words.next().unwrap_or("");
                let r = v.parse::<f64>().ok().filter(|r| r.is_finite() && *r > 0.0);
                res =
                    Some(r.ok_or_else(|| {
                        bad(format!("res `{v}` is not a positive length in metres"))
                    })?);
            }
            Some("data") => break,
            Some(_) => continue, // OctoMap skips unknown keywords too
        }
    }
    let missing = |f: &str| BtError::Header {
        line: line_no,
        reason: format!("no `{f}` line before `data`"),
    };
    match id.as_deref() {
        Some("OcTree") => {}
        Some(other) => {
            return Err(BtError::Header {
                line: line_no,
                reason: format!("id is `{other}`; only OcTree is read"),
            })
        }
        None => return Err(missing("id")),
    }
    Ok((
        size.ok_or_else(|| missing("size"))?,
        res.ok_or_else(|| missing("res"))?,
        at,
    ))
}

fn read_node(
    tree: &mut Octree,
    node: u32,
    bytes: &[u8],
    at: &mut usize,
    expected: usize,
) -> Result<(), BtError> {
    let Some(b) = bytes.get(*at..*at + 2) else {
        return Err(BtError::Truncated {
            offset: bytes.len(),
            nodes: tree.size(),
            expected,
        });
    };
    let (b0, b1) = (b[0], b[1]);
    *at += 2;
    let (min, max) = tree.bounds();
    tree.set_log_odds(node, max); // inner nodes default to occupied, as OctoMap reads them
    let mut inner = Vec::new();
    for i in 0..8 {
        let byte = if i < 4 { b0 } else { b1 };
        match (byte >> (2 * (i % 4))) & 0b11 {
            0b01 => drop(tree.add_child(node, i, min)),
            0b10 => drop(tree.add_child(node, i, max)),
            0b11 => inner.push(tree.add_child(node, i, -200.0)),
            _ => {}
        }
    }
    for c in inner {
        read_node(tree, c, bytes, at, expected)?;
        let m = (0..8)
            .filter_map(|i| tree.child_of(c, i))
            .map(|k| tree.node_log_odds(k))
            .fold(-f32::MAX, f32::max);
        tree.set_log_odds(c, m);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolutions_print_as_cpp_streams_do() {
        for (v, s) in [
            (0.02, "0.02"),
            (0.1, "0.1"),
            (0.015, "0.015"),
            (1.0, "1"),
            (0.05, "0.05"),
            (1e-5, "1e-05"),
            (0.123456789, "0.123457"),
            (2.5e6, "2.5e+06"),
        ] {
            assert_eq!(format_g(v), s, "{v}");
        }
    }

    #[test]
    fn headers_are_checked() {
        assert_eq!(from_bytes(b"hello\n").unwrap_err(), BtError::NotBt);
        let e = from_bytes(b"# Octomap OcTree binary file\nid OcTree\nsize x\nres 0.1\ndata\n")
            .unwrap_err();
        assert!(matches!(e, BtError::Header { line: 3, .. }), "{e}");
        let e =
            from_bytes(b"# Octomap OcTree binary file\nid ColorOcTree\nsize 1\nres 0.1\ndata\n")
                .unwrap_err();
        assert!(e.to_string().contains("only OcTree"), "{e}");
        let e = from_bytes(b"# Octomap OcTree binary file\nid OcTree\nsize 9\nres 0.1\ndata\n\x00")
            .unwrap_err();
        assert!(matches!(e, BtError::Truncated { expected: 9, .. }), "{e}");
        let empty = from_bytes(b"# Octomap OcTree binary file\nid OcTree\nsize 0\nres 0.1\ndata\n")
            .unwrap();
        assert_eq!(empty.size(), 0);
    }
}
