//! The map_builder node's algorithm, usable without DDS.
