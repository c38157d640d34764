//! rosbag2-compatible MCAP writer, reader and tools, usable without DDS.
