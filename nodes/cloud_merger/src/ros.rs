//! ROS messages of the merger: the `bimscan_msgs/CloudRef` announcing a merged site cloud.

use std::path::Path;
use std::time::SystemTime;

use bimscan_maps::cloud::PointCloud;
use bimscan_msgs::bimscan_msgs::CloudRef;
use bimscan_msgs::builtin_interfaces::Time;
use bimscan_msgs::geometry_msgs::Point;
use bimscan_msgs::std_msgs::Header;

/// The CloudRef of the merged `cloud` written to `ply` (made absolute against the working
/// directory), in `frame`, stamped `now`.
pub fn site_cloud(cloud: &PointCloud, ply: &Path, frame: &str, now: SystemTime) -> CloudRef {
    let (lo, hi) = cloud
        .bounds()
        .map(|b| (b.min, b.max))
        .unwrap_or((Default::default(), Default::default()));
    let p = |v: nalgebra::Point3<f32>| Point {
        x: f64::from(v.x),
        y: f64::from(v.y),
        z: f64::from(v.z),
    };
    let now = now
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    let absolute = std::env::current_dir()
        .map(|d| d.join(ply))
        .unwrap_or_else(|_| ply.to_path_buf());
    CloudRef {
        header: Header {
            stamp: Time {
                sec: now.as_secs() as i32,
                nanosec: now.subsec_nanos(),
            },
            frame_id: frame.to_string(),
        },
        uri: format!("file://{}", absolute.display()),
        format: "ply".into(),
        frame_id: frame.to_string(),
        point_count: cloud.len() as u64,
        bounds_min: p(lo),
        bounds_max: p(hi),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;
    use std::time::Duration;

    #[test]
    fn the_site_cloud_names_its_file_frame_bounds_and_stamp() {
        let cloud = PointCloud {
            points: vec![Point3::new(1.0, -2.0, 0.5), Point3::new(3.0, 4.0, 2.5)],
            intensity: None,
            rgb: None,
        };
        let stamp = std::time::UNIX_EPOCH + Duration::from_millis(1_500);
        let m = site_cloud(&cloud, Path::new("/data/site.ply"), "map", stamp);
        assert_eq!(m.uri, "file:///data/site.ply");
        assert_eq!(
            (m.header.stamp.sec, m.header.stamp.nanosec),
            (1, 500_000_000)
        );
        assert_eq!(
            (m.frame_id.as_str(), m.header.frame_id.as_str()),
            ("map", "map")
        );
        assert_eq!(m.point_count, 2);
        assert_eq!(
            (m.bounds_min.x, m.bounds_min.y, m.bounds_min.z),
            (1.0, -2.0, 0.5)
        );
        assert_eq!(
            (m.bounds_max.x, m.bounds_max.y, m.bounds_max.z),
            (3.0, 4.0, 2.5)
        );
        let rel = site_cloud(&cloud, Path::new("site.ply"), "map", stamp);
        assert!(
            rel.uri.starts_with("file:///") && rel.uri.ends_with("/site.ply"),
            "{}",
            rel.uri
        );
    }
}
