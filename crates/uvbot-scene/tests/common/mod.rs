//! The small scene the bad-input tests mutate.

/// A 4 × 4 m room with a table and a card on it.
pub const GOOD: &str = r#"name = "t"
[room]
floor_polygon_m = [[0, 0], [4, 0], [4, 4], [0, 4]]
height_m = 2.5

[[objects]]
id = "table"
class = "table"
position_m = [2, 2, 0]
geometry = { type = "box", size_m = [1.0, 0.6, 0.7] }

[[cards]]
id = "1"
object = "table"
position_m = [2, 2, 0.7]
normal = [0, 0, 1]
"#;
