# Inspection result for one scanned wall (see walls.json of `bimscan walls`).

# GlobalId of the matched BIM wall, empty when the plane matched none
string bim_id
# fitted plane n.x + d = 0, n pointing into the room, in the cloud frame
geometry_msgs/Vector3 plane_normal
float64 plane_d
# 2 m straightedge flatness: largest deviation from a patch plane after noise, mm
float64 flatness_mm
# largest peak-to-valley over the 2 m patches, mm
float64 flatness_ptv_mm
# as-built length between the neighbouring walls at floor level, m
float64 length_m
# floor-to-ceiling height at mid length, m
float64 height_m
# signed offset from the design face, positive into the room, mm
float64 deviation_mm
# tilt from vertical, mm per m
float64 tilt_mm_per_m
# points on the wall
uint64 points
# flatness within the tolerance ("pass" in walls.json; `pass` is a Python keyword)
bool passed
