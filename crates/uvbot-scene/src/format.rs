//! The scene file as written by users: serde structs mirroring the TOML.
//! Every length is in metres, every angle in degrees (the names say so),
//! doses in mJ/cm² (converted to J/m² when the [`crate::Scene`] is built).

use serde::{Deserialize, Serialize};

/// A whole scene file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Name of the scene (free text).
    pub name: String,
    /// Room shell: floor polygon and height.
    pub room: RoomFile,
    /// The objects in the room.
    #[serde(default)]
    pub objects: Vec<ObjectFile>,
    /// Dosimeter cards.
    #[serde(default)]
    pub cards: Vec<CardFile>,
    /// The robot; defaults follow the paper.
    #[serde(default)]
    pub robot: RobotFile,
    /// Dose standards; defaults follow the paper.
    #[serde(default)]
    pub dose: DoseFile,
    /// Surface sampling.
    #[serde(default)]
    pub sampling: SamplingFile,
    /// Which object classes are hotspots (high-touch).
    #[serde(default)]
    pub risk: RiskFile,
    /// People who walk in during the mission ([`crate::people`]).
    #[serde(default)]
    pub people: Vec<crate::people::PersonFile>,
}

/// The room shell: a floor polygon and a height, or one mesh of the whole
/// room from which they are derived ([`crate::room_mesh`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomFile {
    /// Floor polygon, counter-clockwise `[x, y]` corners, m. Derived from
    /// `mesh` when omitted.
    #[serde(
        default,
        deserialize_with = "exact::arrays",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub floor_polygon_m: Vec<[f64; 2]>,
    /// Ceiling height, m. Derived from `mesh` when omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// Where missions start and end (default: beside the door, where the
    /// chassis can turn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_pose: Option<StartPoseFile>,
    /// One mesh of the whole room: its shell gives the floor polygon and
    /// the height, its other parts become objects.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<RoomMeshFile>,
}

/// A room given as one mesh (OBJ, STL or PLY), in room coordinates: metres
/// (or `scale`), z up, the floor at z = 0.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomMeshFile {
    /// Path of the mesh, relative to the scene file.
    pub file: String,
    /// Uniform scale applied to the file's coordinates (default 1: metres).
    #[serde(default = "one")]
    pub scale: f64,
    /// Name patterns (`*` any run of characters, `?` one; case ignored) of
    /// the parts that are the room itself: floor, walls, ceiling. Default
    /// `["floor*", "wall*", "ceiling*", "room*", "shell*"]`.
    #[serde(default = "shell_patterns")]
    pub shell: Vec<String>,
    /// How the mesh is cut into parts: `"groups"` (an OBJ's objects and
    /// groups, `o` / `g`), `"materials"` (an OBJ's `usemtl`) or
    /// `"components"` (connected triangles). Default: groups when the file
    /// has more than one, else components.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split: Option<String>,
    /// How parts become objects: the first rule that matches a part gives
    /// its class (and hotspot, target); a part no rule matches is class
    /// `unknown`.
    #[serde(default)]
    pub parts: Vec<PartRuleFile>,
}

fn shell_patterns() -> Vec<String> {
    ["floor*", "wall*", "ceiling*", "room*", "shell*"]
        .map(String::from)
        .to_vec()
}

/// One rule of a room mesh: which parts (by name or by where they are),
/// and what they are.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartRuleFile {
    /// A name pattern (`*`, `?`; case ignored) the part's name must match.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A box `[[x0, y0, z0], [x1, y1, z1]]`, m, that the middle of the
    /// part's bounds must lie in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region_m: Option<[[f64; 3]; 2]>,
    /// Object class (looked up in the risk table).
    pub class: String,
    /// Overrides the risk table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hotspot: Option<bool>,
    /// Whether its surfaces are targets (default true).
    #[serde(default = "yes")]
    pub target: bool,
}

/// A base pose on the floor.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPoseFile {
    /// Chassis centre `[x, y]`, m.
    #[serde(deserialize_with = "exact::array")]
    pub position_m: [f64; 2],
    /// Heading, degrees from +x.
    #[serde(default)]
    pub yaw_deg: f64,
}

/// One object.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectFile {
    /// Unique id, used by cards.
    pub id: String,
    /// Object class (looked up in the risk table).
    pub class: String,
    /// Overrides the risk table: `true` hotspot, `false` not.
    #[serde(default)]
    pub hotspot: Option<bool>,
    /// Whether its surfaces are disinfection targets (default true); `false`
    /// makes it an occluder only.
    #[serde(default = "yes")]
    pub target: bool,
    /// Origin of the object's frame in the room, m. Boxes and cylinders
    /// stand on this point: centred in x and y, from z = 0 up.
    #[serde(deserialize_with = "exact::array")]
    pub position_m: [f64; 3],
    /// Rotation about the vertical axis, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
    /// The shape.
    pub geometry: GeometryFile,
}

fn yes() -> bool {
    true
}

/// A shape in the object's frame.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum GeometryFile {
    /// A box `size_m = [x, y, z]`, standing on the origin.
    Box {
        /// Edge lengths, m.
        #[serde(deserialize_with = "exact::array")]
        size_m: [f64; 3],
    },
    /// A vertical cylinder standing on the origin.
    Cylinder {
        /// Radius, m.
        radius_m: f64,
        /// Height, m.
        height_m: f64,
    },
    /// A triangle mesh file (OBJ, STL or PLY), path relative to the scene file.
    Mesh {
        /// Path of the mesh.
        file: String,
        /// Uniform scale applied to the file's coordinates (default 1: metres).
        #[serde(default = "one")]
        scale: f64,
    },
    /// A point cloud with normals and areas (binary or ASCII PLY: `x y z nx ny nz area`), in
    /// room coordinates shifted by the object's `position_m` (its `yaw_deg` must be 0), path
    /// relative to the scene file.
    Cloud {
        /// Path of the PLY.
        file: String,
        /// Edge of the cubes that make its solid, m (`uvbot perceive`'s octree resolution).
        voxel_m: f64,
    },
}

fn one() -> f64 {
    1.0
}

/// A dosimeter card.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CardFile {
    /// Unique id.
    pub id: String,
    /// Position of the card's face, m.
    #[serde(deserialize_with = "exact::array")]
    pub position_m: [f64; 3],
    /// Outward normal of the card's face (normalised on load).
    #[serde(deserialize_with = "exact::array")]
    pub normal: [f64; 3],
    /// The object the card sits on.
    pub object: String,
}

/// A lamp type in the file.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampFile {
    /// Emitting length, m.
    pub length_m: f64,
    /// UV-C output, W.
    pub uvc_flux_w: f64,
}

/// The robot.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotFile {
    /// Head tube type. Default: Philips 4 W, 0.9 W UV-C over 0.136 m.
    pub head_lamp: LampFile,
    /// Tube spacing `d` on the head (tubes at +d, 0, −d), m. Default 0.035.
    pub head_spacing_m: f64,
    /// Back tube type. Default: Philips 15 W, 4.0 W UV-C over 0.437 m.
    pub back_lamp: LampFile,
    /// Number of back tubes (vertical, across the chassis' rear edge: see the
    /// insets below). Default 2.
    pub back_lamp_count: usize,
    /// Head standoff from the surface, m. Default 0.30 (paper III.B).
    pub standoff_m: f64,
    /// Fastest head speed along a path, m/s. Default 0.25.
    pub max_head_speed_m_per_s: f64,
    /// Chassis `[length, width, height]`, m. Default 0.8 × 0.6 × 0.9 (paper IV).
    #[serde(deserialize_with = "exact::array")]
    pub chassis_size_m: [f64; 3],
    /// The arm's base sits on the chassis top this far ahead of its centre,
    /// m. Default 0.25. (The arm's reach is the TM5-700's kinematics, see
    /// `uvbot-kinematics`.)
    pub arm_mount_forward_m: f64,
    /// Height of the back tubes' centres above the floor, m. Default 0.35.
    pub back_lamp_height_m: f64,
    /// How far the back tubes' axes stand in from the chassis' rear edge, m.
    /// Default 0.03.
    pub back_lamp_rear_inset_m: f64,
    /// How far the outermost back tubes stand in from the chassis' sides, m
    /// (the tubes are spread evenly between; one tube stands on the centre
    /// line). Default 0.05.
    pub back_lamp_side_inset_m: f64,
    /// Row spacing of the sweep, m. Default 0.15.
    pub row_spacing_m: f64,
    /// Length of one path segment, m. Default 0.10.
    pub segment_length_m: f64,
    /// Head clearance from any object, m. Default 0.05.
    pub clearance_m: f64,
}

impl Default for RobotFile {
    fn default() -> Self {
        RobotFile {
            head_lamp: LampFile {
                length_m: 0.136,
                uvc_flux_w: 0.9,
            },
            head_spacing_m: 0.035,
            back_lamp: LampFile {
                length_m: 0.437,
                uvc_flux_w: 4.0,
            },
            back_lamp_count: 2,
            standoff_m: 0.30,
            max_head_speed_m_per_s: 0.25,
            chassis_size_m: [0.8, 0.6, 0.9],
            arm_mount_forward_m: 0.25,
            back_lamp_height_m: 0.35,
            back_lamp_rear_inset_m: 0.03,
            back_lamp_side_inset_m: 0.05,
            row_spacing_m: 0.15,
            segment_length_m: 0.10,
            clearance_m: 0.05,
        }
    }
}

/// Dose standards, mJ/cm².
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DoseFile {
    /// Planning target on hotspot surfaces. Default 22.
    pub hotspot_target_mj_per_cm2: f64,
    /// Planning target on other surfaces. Default 5.
    pub other_target_mj_per_cm2: f64,
    /// Evaluation threshold of HCR. Default 25.
    pub hcr_threshold_mj_per_cm2: f64,
    /// Evaluation threshold of OCR. Default 5.
    pub ocr_threshold_mj_per_cm2: f64,
    /// Shortest dwell per arm segment, s. Default 0.1 (Algorithm 1).
    pub min_segment_dwell_s: f64,
    /// Longest dwell per arm segment, s. Default 30 (3.3 mm/s over 10 cm):
    /// a narrow face swept by a single row, such as the top of a bed rail,
    /// needs ≈ 70 s of the head near each point to reach 22 mJ/cm², more
    /// than a 10 s cap allows over the few segments that light it.
    pub max_segment_dwell_s: f64,
    /// Longest time the base may stand at one stop with only the back
    /// lamps burning, beyond the arm's sweeps there, s. Default 300. A stop
    /// lasts as long as its sweeps (the back lamps burn throughout) plus at
    /// most this; 0 means the base leaves as soon as the arm is done.
    pub max_stop_dwell_s: f64,
}

impl Default for DoseFile {
    fn default() -> Self {
        DoseFile {
            hotspot_target_mj_per_cm2: 22.0,
            other_target_mj_per_cm2: 5.0,
            hcr_threshold_mj_per_cm2: 25.0,
            ocr_threshold_mj_per_cm2: 5.0,
            min_segment_dwell_s: 0.1,
            max_segment_dwell_s: 30.0,
            max_stop_dwell_s: 300.0,
        }
    }
}

/// Surface sampling.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SamplingFile {
    /// Sampled points per square metre of surface. Default 400 (one per 25 cm²).
    pub points_per_m2: f64,
    /// Seed of the sampler.
    pub seed: u64,
}

impl Default for SamplingFile {
    fn default() -> Self {
        SamplingFile {
            points_per_m2: 400.0,
            seed: 1,
        }
    }
}

/// The class → risk table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RiskFile {
    /// Classes that are hotspots.
    pub hotspot_classes: Vec<String>,
}

/// High-touch classes from the paper (III.A) and infection-control practice.
pub const DEFAULT_HOTSPOT_CLASSES: &[&str] = &[
    "armless_chair",
    "office_chair",
    "chair",
    "examination_table",
    "bed_rail",
    "side_rail",
    "medical_machine",
    "medical_device",
    "monitor",
    "iv_pole",
    "switch",
    "sink",
    "table",
    "overbed_table",
    "door_handle",
    "bedside_cabinet",
];

impl Default for RiskFile {
    fn default() -> Self {
        RiskFile {
            hotspot_classes: DEFAULT_HOTSPOT_CLASSES
                .iter()
                .map(|s| s.to_string())
                .collect(),
        }
    }
}

/// Fixed-length number arrays that refuse extra (or missing) elements:
/// serde's own `[f64; N]` silently drops what follows the N-th element.
pub mod exact {
    use serde::de::{Deserializer, Error, IgnoredAny, SeqAccess, Visitor};
    use serde::Deserialize;

    /// `[f64; N]` read from an array of exactly N numbers.
    #[derive(Debug, Clone, Copy)]
    pub struct Exact<const N: usize>(pub [f64; N]);

    impl<'de, const N: usize> Deserialize<'de> for Exact<N> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V<const N: usize>;
            impl<'de, const N: usize> Visitor<'de> for V<N> {
                type Value = Exact<N>;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    write!(f, "an array of exactly {N} numbers")
                }
                fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Exact<N>, A::Error> {
                    let mut out = [0.0; N];
                    for (k, slot) in out.iter_mut().enumerate() {
                        *slot = seq
                            .next_element::<f64>()?
                            .ok_or_else(|| A::Error::invalid_length(k, &self))?;
                    }
                    let mut n = N;
                    while seq.next_element::<IgnoredAny>()?.is_some() {
                        n += 1;
                    }
                    if n > N {
                        return Err(A::Error::invalid_length(n, &self));
                    }
                    Ok(Exact(out))
                }
            }
            d.deserialize_seq(V::<N>)
        }
    }

    /// For `#[serde(deserialize_with = "exact::array")]` on `[f64; N]`.
    pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        Exact::<N>::deserialize(d).map(|e| e.0)
    }

    /// For `#[serde(deserialize_with = "exact::arrays")]` on `Vec<[f64; N]>`.
    pub fn arrays<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Vec<[f64; N]>, D::Error> {
        Vec::<Exact<N>>::deserialize(d).map(|v| v.into_iter().map(|e| e.0).collect())
    }
}
