# The BIM walls of a storey (published on /bim/walls, transient local).

std_msgs/Header header
BimWall[] walls
