//! The wall_extractor node's algorithm, usable without DDS.
