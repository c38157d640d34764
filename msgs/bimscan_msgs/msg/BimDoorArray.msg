# The BIM doors of a storey (published on /bim/doors, transient local).

std_msgs/Header header
BimDoor[] doors
