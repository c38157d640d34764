# One vertical face of a wall as a plane n.x + d = 0 with its extent.

# unit normal, pointing away from the wall body
geometry_msgs/Vector3 normal
# plane offset: n.x + d = 0 for points x on the face
float64 d
# axis-aligned bounds of the face, metres
geometry_msgs/Point min
geometry_msgs/Point max
