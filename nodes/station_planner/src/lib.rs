//! The station_planner node's algorithm, usable without DDS.
