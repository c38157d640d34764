# One piece of a point cloud sent in bounded-size tiles (large samples break DDS transports).
# All tiles of one cloud share header and cloud_id; a consumer reassembles them once it has
# `count` distinct indices (see bimscan-maps cloud::ros::TileAssembler).

# stamp and frame of the whole cloud
std_msgs/Header header
# identifies the cloud the tile belongs to (e.g. a counter of the publisher)
uint64 cloud_id
# 0-based tile index and number of tiles of the cloud
uint32 index
uint32 count
# points in the whole cloud
uint64 total_points
# this tile's points (fields x, y, z [, intensity] [, rgb])
sensor_msgs/PointCloud2 points
