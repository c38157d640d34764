# All inspected walls of a room and its wireframe (published on /walls/inspection).

# frame_id: the cloud frame
std_msgs/Header header
WallInspection[] walls
# room wireframe: vertices (wall/floor/ceiling plane intersections)
geometry_msgs/Point[] wireframe_vertices
# edges as index pairs into wireframe_vertices: [i0, j0, i1, j1, ...]
uint32[] wireframe_edges
