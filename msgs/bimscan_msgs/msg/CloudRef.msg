# A point cloud stored on disk, announced instead of sent.
# Station scans and merged clouds (tens of millions of points) are too big for one DDS sample;
# the producer writes the file completely, then publishes this reference.

# stamp: capture time; frame_id: the frame `pose` is given in (usually "map")
std_msgs/Header header
# where the points are: file:///absolute/path.ply (a plain absolute path is accepted too)
string uri
# file format: "ply", "e57", "pcd", "las", "laz" or "xyz"
string format
# frame the points in the file are expressed in (e.g. "scanner_station_3")
string frame_id
# pose of frame_id in header.frame_id (identity when the points are already in header.frame_id)
geometry_msgs/Pose pose
# number of points in the file
uint64 point_count
# axis-aligned bounds of the points in frame_id, metres
geometry_msgs/Point bounds_min
geometry_msgs/Point bounds_max
# per-point attributes present in the file (x, y, z, intensity, rgb, ...)
sensor_msgs/PointField[] fields
# hex SHA-256 of the file, empty when not computed
string sha256
