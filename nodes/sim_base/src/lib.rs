//! The sim_base node's algorithm, usable without DDS.
