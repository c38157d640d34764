# A door of the BIM model.

# IFC GlobalId
string global_id
string name
string storey
# GlobalId of the wall the door sits in, empty if unknown
string host_wall_id
# centre of the door opening at floor level; x axis along the wall
geometry_msgs/Pose pose
# clear opening, metres
float64 width
float64 height
