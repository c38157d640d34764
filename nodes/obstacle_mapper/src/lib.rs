//! The obstacle_mapper node's algorithm, usable without DDS.
