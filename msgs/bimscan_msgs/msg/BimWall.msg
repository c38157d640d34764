# A wall of the BIM model as the robot needs it.

# IFC GlobalId (22 characters)
string global_id
string name
# name of the building storey
string storey
# the wall's vertical faces (usually two, more for walls with reveals or curves)
WallFace[] faces
# wall axis at the storey elevation, start and end, metres in the map frame
geometry_msgs/Point axis_start
geometry_msgs/Point axis_end
# metres
float64 thickness
float64 height
