# An elbow joining two pipes.

string id
# ids of the two pipes it joins
string[] pipe_ids
# intersection of the two pipe axes, metres
geometry_msgs/Point corner
# deflection angle: 90 for a 90 degree elbow, 45 for a 45 degree one
float64 angle_deg
# outside radius of the pipe, metres
float64 radius
# bend radius of the torus part, metres (0 when the bend was not seen)
float64 bend_radius
