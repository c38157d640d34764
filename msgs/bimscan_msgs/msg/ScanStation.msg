# One planned scanner station.

# station id, unique within a plan (e.g. "s07")
string id
# station pose in the plan's frame (z = floor height; yaw = heading the robot parks with)
geometry_msgs/Pose pose
# room label the station belongs to (0 = none)
int32 room
# position in the driving tour, 0-based
int32 order
# true once the station has been scanned (kept across re-plans)
bool scanned
