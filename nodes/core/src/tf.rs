//! The TF buffer: transforms between frames over time, without DDS. The runtime's
//! `TfListener` fills one from `/tf` and `/tf_static`; the obstacle mapper fills one from a
//! bag or its subscriptions.
//!
//! Semantics follow ROS 2 tf2:
//! * frames form a forest, one parent per frame (REP-105); a new parent replaces the old
//!   edge (tf2 warns, so do we);
//! * times are integer nanoseconds of ROS time; a lookup at time 0 means "the latest time
//!   every edge of the chain has";
//! * dynamic edges keep [`TfConfig::cache_time_s`] of history before their newest sample
//!   (tf2's default 10 s); static edges hold one transform at all times;
//! * lookups interpolate translation linearly and rotation by slerp between the samples around
//!   the time; outside an edge's history they fail, unless within
//!   [`TfConfig::extrapolation_limit_s`] (0 as in tf2), where the nearest sample is held;
//! * loops, a frame as its own parent, empty names and non-finite values are refused.
//!
//! `lookup(target, source, t)` maps points expressed in `source` into `target`
//! (`p_target = T * p_source`), i.e. `target_T_source`.

use std::collections::{BTreeSet, HashMap, VecDeque};

use nalgebra::Isometry3;

use crate::pose::interpolate;

/// Frames a buffer holds unless told otherwise: far beyond any robot's tree, small enough that
/// a flood of invented frame names cannot exhaust memory.
pub const DEFAULT_MAX_FRAMES: usize = 10_000;

/// Frames listed in an error message.
const LISTED_FRAMES: usize = 20;

/// One transform `parent <- child` at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct StampedTransform {
    /// Parent frame (`header.frame_id`).
    pub parent: String,
    /// Child frame (`child_frame_id`).
    pub child: String,
    /// Stamp (ns of ROS time).
    pub stamp_ns: i64,
    /// Pose of the child in the parent (`parent_T_child`).
    pub transform: Isometry3<f64>,
}

/// What a TF insert or lookup can fail on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TfError {
    /// A frame was never seen.
    #[error("frame '{frame}' is not in the TF tree, so not connected to '{other}' (known frames: {known})")]
    UnknownFrame {
        /// The unknown frame.
        frame: String,
        /// The other frame of the lookup.
        other: String,
        /// Some known frames, for the message.
        known: String,
    },
    /// The two frames are in different trees.
    #[error("frames '{target}' and '{from}' are not connected (known frames: {known})")]
    NotConnected {
        /// Target frame.
        target: String,
        /// Source frame.
        from: String,
        /// Some known frames, for the message.
        known: String,
    },
    /// The parent links loop.
    #[error("loop in the TF tree at '{0}'")]
    Loop(String),
    /// The requested time is outside what an edge's history covers.
    #[error("transform {parent} -> {child} at t={time:.6} s needs extrapolation (history {first:.6}..{last:.6} s)")]
    Extrapolation {
        /// Parent frame of the edge.
        parent: String,
        /// Child frame of the edge.
        child: String,
        /// Requested time (s).
        time: f64,
        /// Oldest sample (s).
        first: f64,
        /// Newest sample (s).
        last: f64,
    },
    /// A transform with NaN/inf, an empty frame or a child equal to its parent was offered.
    #[error("rejected transform {parent} -> {child}: {reason}")]
    BadTransform {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
        /// Why.
        reason: String,
    },
    /// The transform would add frames beyond [`TfConfig::max_frames`].
    #[error("rejected transform {parent} -> {child}: the TF buffer already holds its limit of {limit} frames")]
    TooManyFrames {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
        /// The limit.
        limit: usize,
    },
}

/// How much a [`TfBuffer`] keeps and how far it holds samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TfConfig {
    /// History kept per dynamic edge, seconds before its newest sample.
    pub cache_time_s: f64,
    /// How far (s) a lookup may hold an edge's newest or oldest sample beyond its history
    /// (covers a localizer publishing `map → odom` slower than the laser).
    pub extrapolation_limit_s: f64,
    /// Most frames the buffer holds; transforms naming more are refused.
    pub max_frames: usize,
}

impl Default for TfConfig {
    /// tf2's defaults (10 s of history, no extrapolation) and [`DEFAULT_MAX_FRAMES`].
    fn default() -> Self {
        Self {
            cache_time_s: 10.0,
            extrapolation_limit_s: 0.0,
            max_frames: DEFAULT_MAX_FRAMES,
        }
    }
}

#[derive(Debug, Clone)]
enum Edge {
    Static(Isometry3<f64>),
    /// Time-sorted samples.
    Dynamic(VecDeque<(i64, Isometry3<f64>)>),
}

#[derive(Debug, Clone)]
struct Link {
    parent: String,
    edge: Edge,
}

/// Transforms between frames over time (see the module documentation).
#[derive(Debug, Clone)]
pub struct TfBuffer {
    /// Child frame → edge to its parent.
    links: HashMap<String, Link>,
    /// Every frame ever named (tf2 never forgets a frame id either).
    frames: BTreeSet<String>,
    config: TfConfig,
    cache_ns: i64,
    extrapolation_ns: i64,
}

impl Default for TfBuffer {
    fn default() -> Self {
        Self::new(TfConfig::default())
    }
}

fn secs(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

/// Seconds as integer nanoseconds (rounded), the buffer's time.
pub fn ns_from_secs(s: f64) -> i64 {
    (s * 1e9).round() as i64
}

impl TfBuffer {
    /// An empty buffer.
    pub fn new(config: TfConfig) -> Self {
        Self {
            links: HashMap::new(),
            frames: BTreeSet::new(),
            cache_ns: ns_from_secs(config.cache_time_s),
            extrapolation_ns: ns_from_secs(config.extrapolation_limit_s),
            config,
        }
    }

    /// What the buffer was made with.
    pub fn config(&self) -> &TfConfig {
        &self.config
    }

    /// Adds `parent_T_child` at its stamp; a static transform holds at all times.
    pub fn insert(&mut self, t: StampedTransform, is_static: bool) -> Result<(), TfError> {
        let bad = |reason: &str| TfError::BadTransform {
            parent: t.parent.clone(),
            child: t.child.clone(),
            reason: reason.to_string(),
        };
        if t.parent.is_empty() || t.child.is_empty() {
            return Err(bad("frame names must not be empty"));
        }
        if t.parent == t.child {
            return Err(bad(&format!("frame {} cannot be its own parent", t.child)));
        }
        let finite = t.transform.translation.vector.iter().all(|v| v.is_finite())
            && t.transform.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(bad("transform is not finite"));
        }
        let new_frames = [&t.parent, &t.child]
            .iter()
            .filter(|f| !self.frames.contains(f.as_str()))
            .count();
        if self.frames.len() + new_frames > self.config.max_frames {
            return Err(TfError::TooManyFrames {
                parent: t.parent,
                child: t.child,
                limit: self.config.max_frames,
            });
        }
        self.frames.insert(t.parent.clone());
        self.frames.insert(t.child.clone());

        let link = self.links.entry(t.child.clone()).or_insert_with(|| Link {
            parent: t.parent.clone(),
            edge: if is_static {
                Edge::Static(t.transform)
            } else {
                Edge::Dynamic(VecDeque::new())
            },
        });
        let was_static = matches!(link.edge, Edge::Static(_));
        if link.parent != t.parent {
            tracing::warn!(
                "TF: frame {} re-parented from {} to {}",
                t.child,
                link.parent,
                t.parent
            );
        }
        if link.parent != t.parent || was_static != is_static {
            // The new publisher wins, as in tf2.
            link.parent = t.parent.clone();
            link.edge = Edge::Dynamic(VecDeque::new());
        }
        if is_static {
            link.edge = Edge::Static(t.transform);
            return Ok(());
        }
        let Edge::Dynamic(hist) = &mut link.edge else {
            unreachable!("made dynamic above")
        };
        let stamp = t.stamp_ns;
        match hist.back() {
            None => hist.push_back((stamp, t.transform)),
            Some(&(last, _)) if stamp > last => hist.push_back((stamp, t.transform)),
            Some(_) => {
                let pos = hist.partition_point(|&(s, _)| s < stamp);
                if hist.get(pos).is_some_and(|&(s, _)| s == stamp) {
                    hist[pos] = (stamp, t.transform);
                } else {
                    hist.insert(pos, (stamp, t.transform));
                }
            }
        }
        let newest = hist.back().map_or(stamp, |&(s, _)| s);
        let cutoff = newest.saturating_sub(self.cache_ns);
        while hist.front().is_some_and(|&(s, _)| s < cutoff) {
            hist.pop_front();
        }
        Ok(())
    }

    /// Every frame named so far, sorted.
    pub fn frames(&self) -> Vec<String> {
        self.frames.iter().cloned().collect()
    }

    /// True when `frame` was named as a parent or child.
    pub fn has_frame(&self, frame: &str) -> bool {
        self.frames.contains(frame)
    }

    /// Newest time (ns) at which every dynamic edge between `target` and `source` has a
    /// sample; `i64::MAX` for an all-static chain (any time); `None` when they are not
    /// connected.
    pub fn latest_common_time(&self, target: &str, source: &str) -> Option<i64> {
        let (up_t, up_s) = self.paths(target, source).ok()?;
        let mut t = i64::MAX;
        for frame in up_t.iter().chain(up_s.iter()) {
            if let Some(Link {
                edge: Edge::Dynamic(h),
                ..
            }) = self.links.get(frame)
            {
                t = t.min(h.back()?.0);
            }
        }
        Some(t)
    }

    /// `target_T_source` at `time_ns` (0: the latest common time): maps points in `source`
    /// coordinates into `target`.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        time_ns: i64,
    ) -> Result<Isometry3<f64>, TfError> {
        if target == source {
            return Ok(Isometry3::identity());
        }
        let (up_t, up_s) = self.paths(target, source)?;
        let time_ns = if time_ns == 0 {
            self.latest_common_time(target, source).unwrap_or(0)
        } else {
            time_ns
        };
        let anc_t_target = self.chain(&up_t, time_ns)?;
        let anc_t_source = self.chain(&up_s, time_ns)?;
        Ok(anc_t_target.inverse() * anc_t_source)
    }

    fn known(&self) -> String {
        let mut s: Vec<&str> = self
            .frames
            .iter()
            .take(LISTED_FRAMES)
            .map(String::as_str)
            .collect();
        if self.frames.len() > LISTED_FRAMES {
            s.push("...");
        }
        format!("[{}]", s.join(", "))
    }

    /// The frames from `target` and from `source` up to (not including) their common ancestor.
    fn paths(&self, target: &str, source: &str) -> Result<(Vec<String>, Vec<String>), TfError> {
        for (f, other) in [(target, source), (source, target)] {
            if !self.has_frame(f) {
                return Err(TfError::UnknownFrame {
                    frame: f.to_string(),
                    other: other.to_string(),
                    known: self.known(),
                });
            }
        }
        let up = |start: &str| -> Result<Vec<String>, TfError> {
            let mut path = vec![start.to_string()];
            let mut cur = start;
            while let Some(link) = self.links.get(cur) {
                if path.contains(&link.parent) {
                    return Err(TfError::Loop(link.parent.clone()));
                }
                path.push(link.parent.clone());
                cur = &link.parent;
            }
            Ok(path)
        };
        let pt = up(target)?;
        let ps = up(source)?;
        let Some((it, is)) = pt
            .iter()
            .enumerate()
            .find_map(|(i, f)| ps.iter().position(|g| g == f).map(|j| (i, j)))
        else {
            return Err(TfError::NotConnected {
                target: target.into(),
                from: source.into(),
                known: self.known(),
            });
        };
        Ok((pt[..it].to_vec(), ps[..is].to_vec()))
    }

    /// Product of edges along `frames` (each frame's edge to its parent), i.e.
    /// `ancestor_T_frames[0]`.
    fn chain(&self, frames: &[String], time_ns: i64) -> Result<Isometry3<f64>, TfError> {
        let mut acc = Isometry3::identity();
        for frame in frames.iter().rev() {
            acc *= self.edge_at(frame, &self.links[frame], time_ns)?;
        }
        Ok(acc)
    }

    fn edge_at(&self, child: &str, link: &Link, t: i64) -> Result<Isometry3<f64>, TfError> {
        let hist = match &link.edge {
            Edge::Static(x) => return Ok(*x),
            Edge::Dynamic(h) => h,
        };
        let (Some(&(first, first_t)), Some(&(last, last_t))) = (hist.front(), hist.back()) else {
            unreachable!("a dynamic edge keeps its newest sample")
        };
        let extrapolation = || TfError::Extrapolation {
            parent: link.parent.clone(),
            child: child.to_string(),
            time: secs(t),
            first: secs(first),
            last: secs(last),
        };
        if t >= last {
            return if t - last <= self.extrapolation_ns {
                Ok(last_t)
            } else {
                Err(extrapolation())
            };
        }
        if t <= first {
            return if first - t <= self.extrapolation_ns {
                Ok(first_t)
            } else {
                Err(extrapolation())
            };
        }
        let i = hist.partition_point(|&(s, _)| s <= t);
        let (t0, a) = hist[i - 1];
        if t0 == t {
            return Ok(a); // a sample at exactly that time, as tf2 returns it
        }
        let (t1, b) = hist[i];
        Ok(interpolate(&a, &b, (t - t0) as f64 / (t1 - t0) as f64))
    }
}

#[cfg(test)]
mod tests;
