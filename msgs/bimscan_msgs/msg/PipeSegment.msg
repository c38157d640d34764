# A straight pipe found in a point cloud (see pipes.json of `bimscan pipes`).

string id
# end points on the axis, metres in the cloud frame
geometry_msgs/Point start
geometry_msgs/Point end
# outside radius, metres
float64 radius
# nominal size from the catalogue (e.g. "DN50"), empty when none matched
string nominal
# points supporting the cylinder
uint64 inliers
# RMS distance of the inliers from the cylinder surface, mm
float64 rms_mm
# BIM object type from the mapping rules (e.g. "IfcPipeSegment")
string bim_type
