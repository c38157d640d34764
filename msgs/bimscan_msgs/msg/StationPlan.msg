# A scan-station plan for one storey (published on /scan_stations, transient local).

# frame_id: the map frame the stations are given in
std_msgs/Header header
# stations in tour order
ScanStation[] stations
# fraction of reachable wall-surface cells seen by at least one station, 0..1
float64 wall_coverage
# fraction of reachable floor cells seen, 0..1
float64 floor_coverage
# centres of wall-surface cells no station sees (z = 0)
geometry_msgs/Point[] uncovered
# number of rooms the map was split into
uint32 rooms
