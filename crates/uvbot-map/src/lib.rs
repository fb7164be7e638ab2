//! The room as a map: an occupancy grid ([`GridMap`]) rasterized from a
//! scene ([`GridMap::from_scene`]) or read from a ROS `map_server` PGM +
//! YAML pair ([`ros`]), its Euclidean distance field ([`DistanceField`]),
//! the test of the real rectangular chassis footprint against it
//! ([`Footprint`]), mapping with known poses into a log-odds grid
//! ([`LogOddsGrid`]), and in 3-D into a log-odds octree with OctoMap's
//! semantics ([`Octree`]) read and written as OctoMap's `.bt` ([`bt`]).
//!
//! Frame: the world's x/y in metres. Cell `(i, j)` is column `i` (x) and
//! row `j` (y), row 0 at the lowest y; `origin_m` is the lower-left corner
//! of cell `(0, 0)`, as in ROS (whose image rows run the other way; [`ros`]
//! flips them).
#![warn(missing_docs)]

pub mod bt;
mod distance;
mod footprint;
mod logodds;
pub mod octree;
mod overlay;
pub mod ros;

pub use distance::DistanceField;
pub use footprint::Footprint;
pub use logodds::{LogOddsGrid, LogOddsSettings};
pub use octree::{Cell, Octree, ScanUpdate, SensorModel};

use serde::Serialize;
use uvbot_scene::{point_in_polygon, Scene};

/// What a cell holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Occupancy {
    /// Known free.
    Free,
    /// Known occupied.
    Occupied,
    /// Not known (treated as occupied by planners).
    Unknown,
}

/// A 2-D occupancy grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMap {
    /// Cell edge, m.
    pub resolution_m: f64,
    /// World position of the lower-left corner of cell (0, 0), m.
    pub origin_m: [f64; 2],
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Row-major, row 0 at the lowest y.
    pub cells: Vec<Occupancy>,
}

/// Errors of building or reading a map.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// A file could not be read or written.
    #[error("{file}: {error}")]
    Io {
        /// The file.
        file: String,
        /// Why (printed once: not a `source`, so an error chain does not repeat it).
        error: std::io::Error,
    },
    /// A YAML file is malformed or a field has a wrong value.
    #[error("{file}:{line}: {message}")]
    Yaml {
        /// The file.
        file: String,
        /// 1-based line (0 when unknown).
        line: usize,
        /// What was wrong and what was expected.
        message: String,
    },
    /// The image is unreadable or does not fit the YAML.
    #[error("{file}: {message}")]
    Image {
        /// The file.
        file: String,
        /// What was wrong.
        message: String,
    },
    /// A setting is out of range.
    #[error("map setting `{field}` is {value}; expected {expected}")]
    Setting {
        /// The field.
        field: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        expected: &'static str,
    },
}

/// Most cells of a grid map (rasterized or read).
pub const MAX_CELLS: f64 = 1e8;

/// How to rasterize a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterSettings {
    /// Cell edge, m. Default 0.025 (fine enough that the raster's
    /// conservative margin stays below the stops' 5 cm clearance).
    pub resolution_m: f64,
    /// Objects whose lowest point is below this height block the chassis,
    /// m. Default: the robot's chassis height.
    pub block_below_m: f64,
}

impl RasterSettings {
    /// The defaults for a scene's robot.
    pub fn for_scene(scene: &Scene) -> Self {
        RasterSettings {
            resolution_m: 0.025,
            block_below_m: scene.robot.chassis_size_m.z,
        }
    }
}

impl GridMap {
    /// An all-`fill` grid.
    pub fn new(
        resolution_m: f64,
        origin_m: [f64; 2],
        width: usize,
        height: usize,
        fill: Occupancy,
    ) -> Self {
        GridMap {
            resolution_m,
            origin_m,
            width,
            height,
            cells: vec![fill; width * height],
        }
    }

    /// The planning map of a scene: a cell is free only where its square lies
    /// wholly on the floor (a wall's corner poking into a cell makes it
    /// occupied, as a triangle's does), and occupied under every object that
    /// reaches below `block_below_m` (its triangles projected onto the
    /// floor). One cell of border around the floor's bounding box is
    /// occupied too.
    pub fn from_scene(scene: &Scene, settings: &RasterSettings) -> Result<Self, MapError> {
        let r = settings.resolution_m;
        if !(r.is_finite() && r > 0.0 && r <= 1.0) {
            return Err(MapError::Setting {
                field: "resolution_m",
                value: r.to_string(),
                expected: "a cell edge in (0, 1] m",
            });
        }
        let (mut x0, mut y0, mut x1, mut y1) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for v in &scene.floor_polygon_m {
            x0 = x0.min(v[0]);
            y0 = y0.min(v[1]);
            x1 = x1.max(v[0]);
            y1 = y1.max(v[1]);
        }
        let origin = [x0 - r, y0 - r];
        let cells = ((x1 - x0) / r + 2.0) * ((y1 - y0) / r + 2.0);
        if cells > MAX_CELLS {
            return Err(MapError::Setting {
                field: "resolution_m",
                value: format!(
                    "{r} (a {:.1} × {:.1} m room gives {cells:.2e} cells)",
                    x1 - x0,
                    y1 - y0
                ),
                expected: "a grid of at most 1e8 cells",
            });
        }
        let width = ((x1 - x0) / r).ceil() as usize + 2;
        let height = ((y1 - y0) / r).ceil() as usize + 2;
        let mut map = GridMap::new(r, origin, width, height, Occupancy::Occupied);
        for j in 0..height {
            for i in 0..width {
                if square_inside(&scene.floor_polygon_m, map.center(i, j), 0.5 * r) {
                    map.cells[j * width + i] = Occupancy::Free;
                }
            }
        }
        for obj in &scene.objects {
            let (lo, _) = obj.bounds();
            if lo.z >= settings.block_below_m {
                continue;
            }
            for t in &obj.triangles {
                let tri = [[t[0].x, t[0].y], [t[1].x, t[1].y], [t[2].x, t[2].y]];
                map.fill_triangle(&tri);
            }
        }
        Ok(map)
    }

    /// Marks occupied every cell whose square meets the triangle (a
    /// conservative raster: the triangle grown by half a cell diagonal).
    fn fill_triangle(&mut self, tri: &[[f64; 2]; 3]) {
        let r = self.resolution_m;
        let grow = 0.5 * r * std::f64::consts::SQRT_2;
        let xs = tri.iter().map(|p| p[0]);
        let ys = tri.iter().map(|p| p[1]);
        let (xa, xb) = (
            xs.clone().fold(f64::INFINITY, f64::min),
            xs.fold(f64::NEG_INFINITY, f64::max),
        );
        let (ya, yb) = (
            ys.clone().fold(f64::INFINITY, f64::min),
            ys.fold(f64::NEG_INFINITY, f64::max),
        );
        let Some((i0, j0)) = self.clamped_cell(xa - grow, ya - grow) else {
            return;
        };
        let Some((i1, j1)) = self.clamped_cell(xb + grow, yb + grow) else {
            return;
        };
        for j in j0..=j1 {
            for i in i0..=i1 {
                let [x, y] = self.center(i, j);
                if distance_to_triangle(tri, x, y) <= grow {
                    self.cells[j * self.width + i] = Occupancy::Occupied;
                }
            }
        }
    }

    fn clamped_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fi = ((x - self.origin_m[0]) / self.resolution_m).floor();
        let fj = ((y - self.origin_m[1]) / self.resolution_m).floor();
        if !(fi.is_finite() && fj.is_finite()) {
            return None;
        }
        let i = fi.clamp(0.0, (self.width - 1) as f64) as usize;
        let j = fj.clamp(0.0, (self.height - 1) as f64) as usize;
        Some((i, j))
    }

    /// Centre of a cell, m.
    pub fn center(&self, i: usize, j: usize) -> [f64; 2] {
        [
            self.origin_m[0] + (i as f64 + 0.5) * self.resolution_m,
            self.origin_m[1] + (j as f64 + 0.5) * self.resolution_m,
        ]
    }

    /// The cell that holds a world point, if it is on the map.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fi = ((x - self.origin_m[0]) / self.resolution_m).floor();
        let fj = ((y - self.origin_m[1]) / self.resolution_m).floor();
        if fi >= 0.0 && fj >= 0.0 && fi < self.width as f64 && fj < self.height as f64 {
            Some((fi as usize, fj as usize))
        } else {
            None
        }
    }

    /// A cell's value.
    pub fn get(&self, i: usize, j: usize) -> Occupancy {
        self.cells[j * self.width + i]
    }

    /// Whether a cell is known free.
    pub fn is_free(&self, i: usize, j: usize) -> bool {
        self.get(i, j) == Occupancy::Free
    }

    /// Whether a world point is on a known-free cell.
    pub fn is_free_at(&self, x: f64, y: f64) -> bool {
        self.cell_of(x, y).is_some_and(|(i, j)| self.is_free(i, j))
    }

    /// Free cells, and their share of the map.
    pub fn free_cells(&self) -> usize {
        self.cells.iter().filter(|c| **c == Occupancy::Free).count()
    }
}

/// Distance from a point to a filled triangle (0 inside).
fn distance_to_triangle(t: &[[f64; 2]; 3], x: f64, y: f64) -> f64 {
    if point_in_polygon(t, x, y) {
        return 0.0;
    }
    (0..3)
        .map(|k| distance_to_segment(t[k], t[(k + 1) % 3], x, y))
        .fold(f64::INFINITY, f64::min)
}

fn distance_to_segment(a: [f64; 2], b: [f64; 2], x: f64, y: f64) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((x - a[0]) * dx + (y - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (px, py) = (a[0] + s * dx - x, a[1] + s * dy - y);
    (px * px + py * py).sqrt()
}

/// Whether the square of half-edge `h` about `c` lies wholly inside the
/// simple polygon `poly` (its boundary counts as inside): its corners are
/// inside (tested 1 µm in from them, so a square against a wall is), and
/// no vertex of the polygon lies within it (a corner of the room poking in
/// between the square's corners).
fn square_inside(poly: &[[f64; 2]], c: [f64; 2], h: f64) -> bool {
    let e = h - 1e-6;
    let corners = [[-e, -e], [e, -e], [e, e], [-e, e]];
    corners
        .iter()
        .all(|d| point_in_polygon(poly, c[0] + d[0], c[1] + d[1]))
        && !poly
            .iter()
            .any(|v| (v[0] - c[0]).abs() < e && (v[1] - c[1]).abs() < e)
}
