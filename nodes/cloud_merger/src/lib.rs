//! Merging FARO station clouds into one site cloud, usable without DDS.
//!
//! The robot knows where each station was (its localization on the BIM map), so
//! registration starts from those poses: [`merge_stations`] aligns each station by robust
//! point-to-plane ICP ([`icp::align`]) against the stations placed before it, refines every
//! station against all others, refuses corrections that are implausibly large or poorly
//! supported (keeping the prior and saying why), and concatenates the clouds in `map`.

pub mod icp;
pub mod merge;
pub mod ros;
pub mod store;

pub use merge::{merge_stations, MergeError, MergeParams, MergeResult, StationCloud};
