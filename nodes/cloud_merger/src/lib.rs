//! The cloud_merger node's algorithm, usable without DDS.
