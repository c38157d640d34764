//! Known-answer rooms: a design room, the as-built room that deviates from it (walls offset,
//! tilted, with smooth bumps), a terrestrial-scanner simulator with real occlusion, and the
//! design IFC of the same room.
//!
//! The design room is a prism over a counter-clockwise polygon of inner wall faces. The
//! as-built room moves each wall face along its inward normal by `offset`, tilts it by
//! `tilt_mm_per_m` and adds Gaussian bumps; floor and ceiling move by their own offsets.
//! Everything the inspection measures is known exactly from these numbers ([`truth`]), with
//! this module's own plane geometry (maps' total-least-squares fit), independent of the wall
//! extractor's.

pub mod ifc;
pub mod scan;
pub mod truth;

use bimscan_maps::cloud::plane::Plane;
use nalgebra::{Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// The plane through `point` with `normal` (normalised here).
pub fn plane_through(point: &Point3<f64>, normal: &Vector3<f64>) -> Plane {
    let n = normal.normalize();
    Plane {
        normal: n,
        d: -n.dot(&point.coords),
    }
}

/// Signed distance of `p` from `plane` (positive on the normal's side), in f64.
pub fn distance(plane: &Plane, p: &Point3<f64>) -> f64 {
    plane.normal.dot(&p.coords) + plane.d
}

/// The point where three planes meet, or `None` when they are (nearly) dependent.
fn intersect_three(a: &Plane, b: &Plane, c: &Plane) -> Option<Point3<f64>> {
    let m = Matrix3::from_rows(&[
        a.normal.transpose(),
        b.normal.transpose(),
        c.normal.transpose(),
    ]);
    if m.determinant().abs() < 1e-6 {
        return None;
    }
    m.lu()
        .solve(&Vector3::new(-a.d, -b.d, -c.d))
        .map(Point3::from)
}

/// A smooth bump on a wall face: `amplitude * exp(-r²/(2 sigma²))` along the inward normal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bump {
    /// Position along the wall from its design start corner (metres).
    pub u: f64,
    /// Height above the design floor (metres).
    pub z: f64,
    /// Peak displacement into the room (metres; negative = a dent).
    pub amplitude: f64,
    /// Gaussian width (metres).
    pub sigma: f64,
}

/// How one wall was actually built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct WallAsBuilt {
    /// Offset of the face at mid height from the design face, positive into the room (m).
    pub offset: f64,
    /// Lean of the face: horizontal displacement per metre of height, positive = the top
    /// leans into the room (mm/m).
    pub tilt_mm_per_m: f64,
    /// Smooth unevenness.
    pub bumps: Vec<Bump>,
}

/// A door opening through a wall (the leaf stands open, outside the scanned room).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DoorSpec {
    /// Index of the host wall (edge `wall` of the polygon).
    pub wall: usize,
    /// Distance of the left jamb from the wall's design start corner (m).
    pub u: f64,
    /// Clear width (m).
    pub width: f64,
    /// Clear height (m).
    pub height: f64,
}

/// An axis-aligned box standing in the room (furniture, a cabinet): occludes and must not
/// become a wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClutterBox {
    /// Minimum corner (m).
    pub min: [f64; 3],
    /// Maximum corner (m).
    pub max: [f64; 3],
}

/// A known-answer room: design and as-built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomSpec {
    /// Short name (used in file names).
    pub name: String,
    /// Design inner-face polygon, counter-clockwise seen from above (m, map frame).
    pub corners: Vec<[f64; 2]>,
    /// Design floor level (m).
    pub floor_z: f64,
    /// Design clear height floor to ceiling (m).
    pub height: f64,
    /// Wall thickness (m).
    pub wall_thickness: f64,
    /// Floor and roof slab thickness (m).
    pub slab_thickness: f64,
    /// As-built deviations, one per polygon edge (edge i runs from corner i to i+1).
    pub walls: Vec<WallAsBuilt>,
    /// As-built floor level minus design (m).
    pub floor_offset: f64,
    /// As-built ceiling level minus design (m).
    pub ceiling_offset: f64,
    /// Door openings.
    pub doors: Vec<DoorSpec>,
    /// Furniture.
    pub clutter: Vec<ClutterBox>,
}

impl RoomSpec {
    /// Number of walls.
    pub fn wall_count(&self) -> usize {
        self.corners.len()
    }

    /// Design start and end corner of wall `i` (2D).
    pub fn design_edge(&self, i: usize) -> ([f64; 2], [f64; 2]) {
        let n = self.corners.len();
        (self.corners[i], self.corners[(i + 1) % n])
    }

    /// Unit direction of wall `i` (horizontal) and its inward normal (horizontal).
    pub fn wall_axes(&self, i: usize) -> (Vector3<f64>, Vector3<f64>) {
        let (a, b) = self.design_edge(i);
        let t = Vector3::new(b[0] - a[0], b[1] - a[1], 0.0).normalize();
        // Counter-clockwise polygon: the interior is on the left of each edge.
        let n = Vector3::new(-t.y, t.x, 0.0);
        (t, n)
    }

    /// The design inner face of wall `i`, normal into the room.
    pub fn design_plane(&self, i: usize) -> Plane {
        let (a, _) = self.design_edge(i);
        let (_, n) = self.wall_axes(i);
        plane_through(&Point3::new(a[0], a[1], 0.0), &n)
    }

    /// The as-built flat face of wall `i` (before bumps), normal into the room.
    pub fn asbuilt_plane(&self, i: usize) -> Plane {
        let (a, _) = self.design_edge(i);
        let (_, n_h) = self.wall_axes(i);
        let w = &self.walls[i];
        let z_mid = self.floor_z + self.height / 2.0;
        let tau = w.tilt_mm_per_m / 1000.0;
        // Face: n_h·(p - a) = offset + tau (z - z_mid)  =>  normal (n_h, -tau).
        let normal = Vector3::new(n_h.x, n_h.y, -tau);
        let point = Point3::new(a[0], a[1], z_mid) + n_h * w.offset;
        plane_through(&point, &normal)
    }

    /// As-built floor plane (normal up, into the room).
    pub fn floor_plane(&self) -> Plane {
        Plane {
            normal: Vector3::z(),
            d: -(self.floor_z + self.floor_offset),
        }
    }

    /// As-built ceiling plane (normal down, into the room).
    pub fn ceiling_plane(&self) -> Plane {
        Plane {
            normal: -Vector3::z(),
            d: self.floor_z + self.height + self.ceiling_offset,
        }
    }

    /// As-built corner where wall `i - 1` meets wall `i`, at floor (`false`) or ceiling
    /// (`true`) level.
    pub fn asbuilt_corner(&self, i: usize, ceiling: bool) -> Point3<f64> {
        let n = self.corners.len();
        let prev = self.asbuilt_plane((i + n - 1) % n);
        let this = self.asbuilt_plane(i);
        let level = if ceiling {
            self.ceiling_plane()
        } else {
            self.floor_plane()
        };
        intersect_three(&prev, &this, &level).expect("adjacent walls of a room are not parallel")
    }

    /// Bump displacement of wall `i` at (`u` along the wall from its design start, `z`).
    pub fn bump_at(&self, i: usize, u: f64, z: f64) -> f64 {
        self.walls[i]
            .bumps
            .iter()
            .map(|b| {
                let r2 = (u - b.u).powi(2) + (z - b.z).powi(2);
                b.amplitude * (-r2 / (2.0 * b.sigma * b.sigma)).exp()
            })
            .sum()
    }

    /// Position along wall `i` of point `p`, measured from the design start corner.
    pub fn u_of(&self, i: usize, p: &Point3<f64>) -> f64 {
        let (a, _) = self.design_edge(i);
        let (t, _) = self.wall_axes(i);
        t.dot(&(p.coords - Vector3::new(a[0], a[1], 0.0)))
    }

    /// True when (`u`, `z`) of wall `i` lies inside one of its door openings.
    pub fn in_door(&self, i: usize, u: f64, z: f64) -> bool {
        let zf = self.floor_z + self.floor_offset;
        self.doors
            .iter()
            .any(|d| d.wall == i && u > d.u && u < d.u + d.width && z < zf + d.height)
    }

    /// The true as-built surface point of wall `i` at (`u`, `z`) (flat face plus bumps).
    pub fn true_surface_point(&self, i: usize, u: f64, z: f64) -> Point3<f64> {
        let plane = self.asbuilt_plane(i);
        let (a, _) = self.design_edge(i);
        let (t, _) = self.wall_axes(i);
        // Point on the flat face with the given u and z: move along the horizontal normal.
        let base = Point3::new(a[0], a[1], z) + t * u;
        let n_h = Vector3::new(plane.normal.x, plane.normal.y, 0.0);
        let s = -distance(&plane, &base) / plane.normal.dot(&n_h);
        base + n_h * s + plane.normal * self.bump_at(i, u, z)
    }
}

/// How the simulated scanner scans.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScanSpec {
    /// Scanner centres (m, map frame).
    pub stations: Vec<[f64; 3]>,
    /// Angular step in azimuth and elevation (degrees).
    pub step_deg: f64,
    /// Range noise, one sigma (m).
    pub noise_sigma: f64,
    /// Lowest elevation seen (degrees; the tripod/robot hides what is below).
    pub min_elevation_deg: f64,
    /// RNG seed.
    pub seed: u64,
}

impl ScanSpec {
    /// A FARO-like scan from `stations` with 1 mm noise at `step_deg`.
    pub fn new(stations: Vec<[f64; 3]>, step_deg: f64) -> Self {
        Self {
            stations,
            step_deg,
            noise_sigma: 0.001,
            min_elevation_deg: -60.0,
            seed: 7,
        }
    }

    /// The step that gives roughly `points` returns for a closed room (solid angle above the
    /// tripod cone, all stations together).
    pub fn step_for_points(stations: usize, min_elevation_deg: f64, points: usize) -> f64 {
        let solid = 2.0 * std::f64::consts::PI * (1.0 + min_elevation_deg.to_radians().sin().abs());
        ((solid * stations as f64) / points as f64)
            .sqrt()
            .to_degrees()
    }
}

/// A 5 m x 4 m rectangular room, 2.7 m high, door in wall 3, a cabinet; one station.
pub fn rectangular_room() -> RoomSpec {
    RoomSpec {
        name: "rect".into(),
        corners: vec![[0.0, 0.0], [5.0, 0.0], [5.0, 4.0], [0.0, 4.0]],
        floor_z: 0.0,
        height: 2.7,
        wall_thickness: 0.2,
        slab_thickness: 0.25,
        walls: vec![
            WallAsBuilt {
                offset: 0.012,
                tilt_mm_per_m: 0.0,
                bumps: vec![Bump {
                    u: 1.8,
                    z: 1.3,
                    amplitude: 0.006,
                    sigma: 0.35,
                }],
            },
            WallAsBuilt {
                offset: -0.008,
                tilt_mm_per_m: 2.0,
                bumps: vec![Bump {
                    u: 2.0,
                    z: 1.6,
                    amplitude: 0.003,
                    sigma: 0.5,
                }],
            },
            WallAsBuilt {
                offset: 0.025,
                tilt_mm_per_m: 0.0,
                bumps: vec![
                    Bump {
                        u: 1.5,
                        z: 1.2,
                        amplitude: 0.008,
                        sigma: 0.4,
                    },
                    Bump {
                        u: 3.6,
                        z: 1.5,
                        amplitude: -0.004,
                        sigma: 0.3,
                    },
                ],
            },
            WallAsBuilt {
                offset: 0.0,
                tilt_mm_per_m: -1.5,
                bumps: vec![],
            },
        ],
        floor_offset: 0.004,
        ceiling_offset: -0.006,
        doors: vec![DoorSpec {
            wall: 3,
            u: 1.2,
            width: 0.9,
            height: 2.1,
        }],
        clutter: vec![ClutterBox {
            min: [4.2, 1.2, 0.0],
            max: [4.75, 2.2, 1.1],
        }],
    }
}

/// An L-shaped room 7 m x 6 m with a reflex corner, door, table; needs several stations.
pub fn l_shaped_room() -> RoomSpec {
    RoomSpec {
        name: "lshape".into(),
        corners: vec![
            [0.0, 0.0],
            [7.0, 0.0],
            [7.0, 3.5],
            [3.5, 3.5],
            [3.5, 6.0],
            [0.0, 6.0],
        ],
        floor_z: 0.0,
        height: 2.8,
        wall_thickness: 0.24,
        slab_thickness: 0.25,
        walls: vec![
            WallAsBuilt {
                offset: 0.030,
                tilt_mm_per_m: 0.0,
                bumps: vec![Bump {
                    u: 4.5,
                    z: 1.0,
                    amplitude: 0.005,
                    sigma: 0.3,
                }],
            },
            WallAsBuilt {
                offset: -0.015,
                tilt_mm_per_m: 1.0,
                bumps: vec![],
            },
            WallAsBuilt {
                offset: 0.005,
                tilt_mm_per_m: 0.0,
                bumps: vec![Bump {
                    u: 1.7,
                    z: 1.8,
                    amplitude: -0.007,
                    sigma: 0.45,
                }],
            },
            WallAsBuilt {
                offset: 0.018,
                tilt_mm_per_m: 0.0,
                bumps: vec![Bump {
                    u: 1.2,
                    z: 1.4,
                    amplitude: 0.002,
                    sigma: 0.3,
                }],
            },
            WallAsBuilt {
                offset: -0.022,
                tilt_mm_per_m: -2.5,
                bumps: vec![],
            },
            WallAsBuilt {
                offset: 0.010,
                tilt_mm_per_m: 0.0,
                bumps: vec![
                    Bump {
                        u: 2.0,
                        z: 1.0,
                        amplitude: 0.004,
                        sigma: 0.35,
                    },
                    Bump {
                        u: 4.2,
                        z: 2.0,
                        amplitude: 0.006,
                        sigma: 0.4,
                    },
                ],
            },
        ],
        floor_offset: -0.003,
        ceiling_offset: 0.008,
        doors: vec![DoorSpec {
            wall: 5,
            u: 0.6,
            width: 1.0,
            height: 2.1,
        }],
        clutter: vec![ClutterBox {
            min: [5.0, 1.0, 0.0],
            max: [6.2, 1.8, 0.75],
        }],
    }
}

/// A pentagon room with a diagonal wall (45 degrees) and two doors.
pub fn diagonal_room() -> RoomSpec {
    RoomSpec {
        name: "diagonal".into(),
        corners: vec![[0.0, 0.0], [6.0, 0.0], [6.0, 2.5], [3.5, 5.0], [0.0, 5.0]],
        floor_z: 0.0,
        height: 2.6,
        wall_thickness: 0.2,
        slab_thickness: 0.22,
        walls: vec![
            WallAsBuilt {
                offset: 0.002,
                tilt_mm_per_m: 0.0,
                bumps: vec![],
            },
            WallAsBuilt {
                offset: 0.020,
                tilt_mm_per_m: 0.0,
                bumps: vec![Bump {
                    u: 1.2,
                    z: 1.3,
                    amplitude: 0.005,
                    sigma: 0.3,
                }],
            },
            WallAsBuilt {
                offset: -0.012,
                tilt_mm_per_m: 1.5,
                bumps: vec![Bump {
                    u: 1.8,
                    z: 1.5,
                    amplitude: 0.007,
                    sigma: 0.4,
                }],
            },
            WallAsBuilt {
                offset: 0.026,
                tilt_mm_per_m: 0.0,
                bumps: vec![],
            },
            WallAsBuilt {
                offset: -0.005,
                tilt_mm_per_m: 0.0,
                bumps: vec![Bump {
                    u: 3.0,
                    z: 1.1,
                    amplitude: -0.003,
                    sigma: 0.5,
                }],
            },
        ],
        floor_offset: 0.0,
        ceiling_offset: 0.005,
        doors: vec![
            DoorSpec {
                wall: 0,
                u: 3.8,
                width: 0.9,
                height: 2.05,
            },
            DoorSpec {
                wall: 4,
                u: 1.0,
                width: 0.8,
                height: 2.05,
            },
        ],
        clutter: vec![ClutterBox {
            min: [0.3, 0.3, 0.0],
            max: [1.5, 1.0, 0.8],
        }],
    }
}

/// A known-answer room by name (`rect`, `lshape`, `diagonal`) with the scanner stations
/// that see all of its walls.
pub fn named_room(name: &str) -> Option<(RoomSpec, Vec<[f64; 3]>)> {
    match name {
        "rect" => Some((rectangular_room(), vec![[2.4, 2.1, 1.5]])),
        "lshape" => Some((
            l_shaped_room(),
            vec![[1.75, 1.75, 1.5], [5.3, 1.7, 1.5], [1.8, 4.8, 1.5]],
        )),
        "diagonal" => Some((diagonal_room(), vec![[2.0, 2.2, 1.5], [4.6, 1.4, 1.5]])),
        _ => None,
    }
}
