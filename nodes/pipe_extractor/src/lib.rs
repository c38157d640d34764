//! The pipe_extractor node's algorithm, usable without DDS.
