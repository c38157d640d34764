//! The Ridgeback (0.96 x 0.79 m) through 0.9 m doors off a corridor, entered from the
//! side: the base must turn onto the door's axis where it has room, then drive straight
//! through (5 cm a side), and never touch anything. The geometry of the demo site's doors.

use std::path::Path;

use bimscan_core::robot::RobotModel;
use bimscan_core::Pose2;
use bimscan_formats::world::WorldSpec;
use bimscan_maps::grid::{GridGeometry, OccupancyGrid, FREE, OCCUPIED};
use bimscan_sim::base::{drive_route_with, SimParams, Simulator, World};

/// 10 x 8 m at 5 cm: a corridor (y 2.125..3.875, 1.75 m) between 0.25 m walls; a 0.9 m
/// door into the north room at x 6.0..6.9 and one into the south room at x 2.0..2.9.
fn site() -> OccupancyGrid {
    let g = GridGeometry {
        width: 200,
        height: 160,
        resolution: 0.05,
        origin: [0.0, 0.0],
    };
    let mut m = OccupancyGrid::filled(g, FREE);
    for c in 0..200 {
        for r in 0..160 {
            let [x, y] = g.cell_center(c, r);
            let border = c < 2 || r < 2 || c >= 198 || r >= 158;
            let south_wall = (1.875..2.125).contains(&y) && !(2.0..2.9).contains(&x);
            let north_wall = (3.875..4.125).contains(&y) && !(6.0..6.9).contains(&x);
            if border || south_wall || north_wall {
                m.set(c, r, OCCUPIED);
            }
        }
    }
    m
}

#[test]
fn the_base_aligns_and_passes_door_after_door_without_touching() {
    let world = World::new(site(), WorldSpec::default(), Path::new(".")).unwrap();
    let robot = RobotModel::ridgeback("front_laser").unwrap();
    let params = SimParams {
        faults: Vec::new(),
        ..SimParams::default()
    };
    let start = Pose2::new(1.0, 3.0, 0.0);
    let mut sim = Simulator::new(world, robot, params, start).unwrap();
    // North room (entered diagonally from the corridor's west), south room, a spot beside
    // the north door inside the room (no room to turn there), back to the corridor.
    let goals = [
        Pose2::new(7.5, 5.5, 0.0),
        Pose2::new(2.45, 0.8, 0.0),
        Pose2::new(5.3, 4.75, 0.0),
        Pose2::new(9.0, 3.0, 0.0),
    ];
    let (ticks, skipped) = drive_route_with(&mut sim, &goals, 120.0, true).unwrap();
    assert!(skipped.is_empty(), "skipped {skipped:?}");
    assert!(!sim.was_blocked(), "the footprint touched something");
    // It went through both doors: ticks north of the north wall and south of the south wall.
    assert!(ticks.iter().any(|t| t.true_pose.y > 4.6));
    assert!(ticks.iter().any(|t| t.true_pose.y < 1.4));
}
