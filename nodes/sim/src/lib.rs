//! The simulation room of bimscan: what stands in for hardware and for a real site.
//!
//! * [`scanner`]: the one terrestrial laser scanner (FARO Focus S70 angular pattern, blind
//!   cone, range noise, intensity, occlusion by meshes through parry3d and by exact analytic
//!   cylinders and torus sections).
//! * [`base`]: the simulated Ridgeback (Clearpath base, front Hokuyo UST-10LX, localizer
//!   with injected faults, A* navigation) in the BIM map plus hidden obstacles, and a drive
//!   recorded to MCAP; the `sim_base` node serves it over DDS.
//! * [`scenes`]: known-answer scene generators and their scoring: rooms of walls
//!   ([`scenes::walls`]), a pipe plant room ([`scenes::pipes`]), synthetic floors
//!   ([`scenes::floors`]), and the scene of a site ([`scenes::site`]).
//!
//! Extractors and the planner use this crate only as a dev-dependency (tests, benchmarks).
//! No DDS.

pub mod base;
pub mod scanner;
pub mod scenes;
