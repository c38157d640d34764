//! Conversions between [`PointCloud`] and `sensor_msgs/PointCloud2`, and bounded-size tiles
//! (`bimscan_msgs/CloudTile`) that a consumer reassembles: large single samples break DDS
//! transports (RustDDS issue 319), so big clouds travel in pieces.

use super::PointCloud;
use bimscan_msgs::bimscan_msgs::CloudTile;
use bimscan_msgs::pointcloud::{self, PointCloud2Reader, PointCloudError};
use bimscan_msgs::sensor_msgs::PointCloud2;
use bimscan_msgs::std_msgs::Header;
use nalgebra::Point3;
use std::collections::BTreeMap;

fn pack_rgb(c: [u8; 3]) -> u32 {
    (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2])
}

fn unpack_rgb(v: u32) -> [u8; 3] {
    [(v >> 16) as u8, (v >> 8) as u8, v as u8]
}

/// One PointCloud2 (fields x, y, z, then intensity and rgb when the cloud has them).
pub fn to_pointcloud2(cloud: &PointCloud, header: Header) -> Result<PointCloud2, PointCloudError> {
    let xyz: Vec<[f32; 3]> = cloud.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let rgb: Option<Vec<u32>> = cloud
        .rgb
        .as_ref()
        .map(|c| c.iter().copied().map(pack_rgb).collect());
    pointcloud::build(header, &xyz, cloud.intensity.as_deref(), rgb.as_deref())
}

/// The points of a PointCloud2 (any field order, step, endianness; see
/// [`PointCloud2Reader`]).
pub fn from_pointcloud2(msg: &PointCloud2) -> Result<PointCloud, PointCloudError> {
    let r = PointCloud2Reader::new(msg)?;
    let c = r.to_columns();
    Ok(PointCloud {
        points: c
            .xyz
            .into_iter()
            .map(|[x, y, z]| Point3::new(x, y, z))
            .collect(),
        intensity: c.intensity,
        rgb: c.rgb.map(|v| v.into_iter().map(unpack_rgb).collect()),
    })
}

/// Splits a cloud into tiles of at most `max_points` points each (in point order).
pub fn to_tiles(
    cloud: &PointCloud,
    header: Header,
    cloud_id: u64,
    max_points: usize,
) -> Result<Vec<CloudTile>, PointCloudError> {
    if max_points == 0 {
        return Err(PointCloudError::TooManyPoints(0));
    }
    let n = cloud.points.len();
    let count = n.div_ceil(max_points).max(1);
    let count32 = u32::try_from(count).map_err(|_| PointCloudError::TooManyPoints(n))?;
    (0..count)
        .map(|i| {
            let range = i * max_points..((i + 1) * max_points).min(n);
            let part = PointCloud {
                points: cloud.points[range.clone()].to_vec(),
                intensity: cloud.intensity.as_ref().map(|v| v[range.clone()].to_vec()),
                rgb: cloud.rgb.as_ref().map(|v| v[range.clone()].to_vec()),
            };
            Ok(CloudTile {
                header: header.clone(),
                cloud_id,
                index: i as u32,
                count: count32,
                total_points: n as u64,
                points: to_pointcloud2(&part, header.clone())?,
            })
        })
        .collect()
}

/// A tile that does not belong with the others.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TileError {
    /// index >= count, or a count of zero.
    #[error("tile {index} of {count} of cloud {cloud_id} is out of range")]
    OutOfRange {
        /// Cloud.
        cloud_id: u64,
        /// Tile index.
        index: u32,
        /// Tile count.
        count: u32,
    },
    /// Tiles of one cloud disagree about count or total.
    #[error("tiles of cloud {0} disagree about the tile count or total points")]
    Inconsistent(u64),
    /// The reassembled cloud does not have `total_points` points.
    #[error("cloud {cloud_id}: tiles hold {got} points, the header says {total}")]
    WrongTotal {
        /// Cloud.
        cloud_id: u64,
        /// Points in the tiles.
        got: usize,
        /// Announced total.
        total: u64,
    },
    /// A tile's PointCloud2 is unreadable.
    #[error("tile {index} of cloud {cloud_id}: {error}")]
    Points {
        /// Cloud.
        cloud_id: u64,
        /// Tile.
        index: u32,
        /// Why.
        error: PointCloudError,
    },
}

struct Partial {
    count: u32,
    total: u64,
    tiles: BTreeMap<u32, PointCloud>,
}

/// Reassembles clouds from their tiles, in any arrival order; duplicates are ignored.
/// Keeps at most `max_pending` incomplete clouds (the oldest ids are dropped first).
pub struct TileAssembler {
    pending: BTreeMap<u64, Partial>,
    max_pending: usize,
}

impl TileAssembler {
    /// An assembler that keeps up to `max_pending` incomplete clouds.
    pub fn new(max_pending: usize) -> Self {
        Self {
            pending: BTreeMap::new(),
            max_pending: max_pending.max(1),
        }
    }

    /// Adds a tile; returns the whole cloud (header, points) once its last tile arrived.
    pub fn push(&mut self, tile: &CloudTile) -> Result<Option<(Header, PointCloud)>, TileError> {
        let id = tile.cloud_id;
        if tile.count == 0 || tile.index >= tile.count {
            return Err(TileError::OutOfRange {
                cloud_id: id,
                index: tile.index,
                count: tile.count,
            });
        }
        let pts = from_pointcloud2(&tile.points).map_err(|error| TileError::Points {
            cloud_id: id,
            index: tile.index,
            error,
        })?;
        let entry = self.pending.entry(id).or_insert_with(|| Partial {
            count: tile.count,
            total: tile.total_points,
            tiles: BTreeMap::new(),
        });
        if entry.count != tile.count || entry.total != tile.total_points {
            self.pending.remove(&id);
            return Err(TileError::Inconsistent(id));
        }
        entry.tiles.entry(tile.index).or_insert(pts);
        if entry.tiles.len() as u32 == entry.count {
            let p = self.pending.remove(&id).expect("entry exists");
            let mut cloud = PointCloud::default();
            let with_i = p.tiles.values().all(|t| t.intensity.is_some());
            let with_rgb = p.tiles.values().all(|t| t.rgb.is_some());
            let mut inten = Vec::new();
            let mut rgb = Vec::new();
            for t in p.tiles.into_values() {
                cloud.points.extend(t.points);
                if with_i {
                    inten.extend(t.intensity.unwrap_or_default());
                }
                if with_rgb {
                    rgb.extend(t.rgb.unwrap_or_default());
                }
            }
            cloud.intensity = with_i.then_some(inten);
            cloud.rgb = with_rgb.then_some(rgb);
            if cloud.points.len() as u64 != p.total {
                return Err(TileError::WrongTotal {
                    cloud_id: id,
                    got: cloud.points.len(),
                    total: p.total,
                });
            }
            return Ok(Some((tile.header.clone(), cloud)));
        }
        while self.pending.len() > self.max_pending {
            let oldest = *self.pending.keys().next().expect("non-empty");
            self.pending.remove(&oldest);
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(n: usize) -> PointCloud {
        PointCloud {
            points: (0..n)
                .map(|i| Point3::new(i as f32, 0.5 * i as f32, -(i as f32)))
                .collect(),
            intensity: Some((0..n).map(|i| i as f32 / 10.0).collect()),
            rgb: Some((0..n).map(|i| [i as u8, 7, 200]).collect()),
        }
    }

    #[test]
    fn pointcloud2_round_trip() {
        let c = cloud(10);
        let msg = to_pointcloud2(&c, Header::default()).unwrap();
        assert_eq!(msg.point_step, 20);
        assert_eq!(from_pointcloud2(&msg).unwrap(), c);
        let plain = PointCloud {
            points: c.points.clone(),
            intensity: None,
            rgb: None,
        };
        assert_eq!(
            from_pointcloud2(&to_pointcloud2(&plain, Header::default()).unwrap()).unwrap(),
            plain
        );
    }

    #[test]
    fn tiles_reassemble_in_any_order() {
        let c = cloud(1003);
        let tiles = to_tiles(
            &c,
            Header {
                frame_id: "map".into(),
                ..Header::default()
            },
            42,
            100,
        )
        .unwrap();
        assert_eq!(tiles.len(), 11);
        assert!(tiles
            .iter()
            .all(|t| t.points.width <= 100 && t.count == 11 && t.total_points == 1003));
        let mut asm = TileAssembler::new(4);
        let mut out = None;
        for i in [3usize, 0, 10, 1, 1, 2, 4, 5, 6, 7, 8, 9] {
            if let Some(done) = asm.push(&tiles[i]).unwrap() {
                out = Some(done);
            }
        }
        let (h, got) = out.expect("complete");
        assert_eq!(h.frame_id, "map");
        assert_eq!(got, c);
        let mut bad = tiles[0].clone();
        bad.index = 11;
        assert!(matches!(asm.push(&bad), Err(TileError::OutOfRange { .. })));
        let mut lying = tiles[0].clone();
        lying.total_points = 5;
        lying.count = 1;
        lying.cloud_id = 7;
        assert!(matches!(
            asm.push(&lying),
            Err(TileError::WrongTotal { .. })
        ));
        assert!(to_tiles(&c, Header::default(), 1, 0).is_err());
        assert_eq!(
            to_tiles(&PointCloud::default(), Header::default(), 1, 10)
                .unwrap()
                .len(),
            1
        );
    }
}
