//! Conversions between [`OccupancyGrid`] and `nav_msgs/OccupancyGrid`.

use super::{GridGeometry, OccupancyGrid};
use bimscan_msgs::geometry_msgs::{Point, Pose, Quaternion};
use bimscan_msgs::nav_msgs::{MapMetaData, OccupancyGrid as GridMsg};
use bimscan_msgs::std_msgs::Header;

/// A `nav_msgs/OccupancyGrid` that does not fit bimscan's grid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RosGridError {
    /// Sizes, resolution or values are inconsistent.
    #[error(transparent)]
    Invalid(#[from] bimscan_msgs::grid::GridError),
    /// The origin is rotated; bimscan grids are axis aligned (origin yaw 0).
    #[error("OccupancyGrid origin is rotated by {yaw_deg:.3} degrees; only yaw 0 is supported")]
    Rotated {
        /// The origin's yaw.
        yaw_deg: f64,
    },
}

/// The message for `grid`, with `header` (frame and stamp); `map_load_time` = header stamp.
pub fn to_msg(grid: &OccupancyGrid, header: Header) -> GridMsg {
    let g = &grid.geometry;
    GridMsg {
        info: MapMetaData {
            map_load_time: header.stamp.clone(),
            resolution: g.resolution as f32,
            width: g.width as u32,
            height: g.height as u32,
            origin: Pose {
                position: Point {
                    x: g.origin[0],
                    y: g.origin[1],
                    z: 0.0,
                },
                orientation: Quaternion::default(),
            },
        },
        header,
        data: grid.data.clone(),
    }
}

/// The grid in a message; refuses inconsistent or rotated grids.
pub fn from_msg(msg: &GridMsg) -> Result<OccupancyGrid, RosGridError> {
    msg.validate()?;
    let yaw = msg.info.origin.orientation.yaw().unwrap_or(0.0);
    if yaw.abs() > 1e-9 {
        return Err(RosGridError::Rotated {
            yaw_deg: yaw.to_degrees(),
        });
    }
    Ok(OccupancyGrid {
        geometry: GridGeometry {
            width: msg.info.width as usize,
            height: msg.info.height as usize,
            resolution: f32_as_decimal(msg.info.resolution),
            origin: [msg.info.origin.position.x, msg.info.origin.position.y],
        },
        data: msg.data.clone(),
    })
}

/// The f64 of the shortest decimal that reads back as `value`: the resolution is f32 on
/// the wire, and 0.05 must come back as 0.05, not 0.0500000007.
fn f32_as_decimal(value: f32) -> f64 {
    value.to_string().parse().unwrap_or(f64::from(value))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_rejections() {
        let geometry = GridGeometry {
            width: 3,
            height: 2,
            resolution: 0.05,
            origin: [-1.5, 2.0],
        };
        let mut g = OccupancyGrid::filled(geometry, super::super::FREE);
        g.set(2, 1, super::super::OCCUPIED);
        g.set(0, 1, super::super::UNKNOWN);
        let header = Header {
            frame_id: "map".into(),
            ..Header::default()
        };
        let msg = to_msg(&g, header);
        assert_eq!(msg.data, vec![0, 0, 0, -1, 0, 100]);
        assert_eq!(msg.info.origin.position.x, -1.5);
        let back = from_msg(&msg).unwrap();
        assert_eq!(back, g);
        let mut rotated = msg.clone();
        rotated.info.origin.orientation = Quaternion::from_yaw(0.5);
        assert!(matches!(
            from_msg(&rotated),
            Err(RosGridError::Rotated { .. })
        ));
        let mut short = msg;
        short.data.pop();
        assert!(matches!(from_msg(&short), Err(RosGridError::Invalid(_))));
    }
}
