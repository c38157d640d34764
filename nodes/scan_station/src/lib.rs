//! The scan_station node's algorithm, usable without DDS.
