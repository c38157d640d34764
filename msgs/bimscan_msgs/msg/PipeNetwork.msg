# Pipes and elbows extracted from a cloud (published on /pipes).

# frame_id: the cloud frame all coordinates are in
std_msgs/Header header
PipeSegment[] pipes
PipeElbow[] elbows
