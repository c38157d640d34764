//! A small TF tree with time-interpolated lookups, enough to place each scan at its stamp.
//!
//! Frames form a forest (one parent per frame, REP-105). Dynamic edges keep a time-sorted
//! history; static edges (`/tf_static`) hold one transform forever. Lookups interpolate
//! translation linearly and rotation by slerp between the two samples around the time, and
//! hold the newest (or oldest) sample for at most `extrapolation_limit` seconds beyond the
//! history, which covers localizers publishing `map → odom` slower than the laser.

use std::collections::{HashMap, VecDeque};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// What a TF lookup can fail on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TfError {
    /// A frame was never seen.
    #[error("frame '{0}' is not in the TF tree")]
    UnknownFrame(String),
    /// The two frames are in different trees.
    #[error("frames '{target}' and '{from}' are not connected")]
    NotConnected {
        /// Target frame.
        target: String,
        /// Source frame.
        from: String,
    },
    /// The requested time is outside what an edge's history covers.
    #[error("transform {parent} -> {child} at t={time:.6} s needs extrapolation (history {first:.6}..{last:.6} s)")]
    Extrapolation {
        /// Parent frame of the edge.
        parent: String,
        /// Child frame of the edge.
        child: String,
        /// Requested time in seconds.
        time: f64,
        /// Oldest sample.
        first: f64,
        /// Newest sample.
        last: f64,
    },
    /// A transform with NaN/inf or a child equal to its parent was offered.
    #[error("rejected transform {parent} -> {child}: {reason}")]
    BadTransform {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
        /// Why.
        reason: String,
    },
}

#[derive(Debug, Clone)]
enum Edge {
    Static(Isometry3<f64>),
    Dynamic(VecDeque<(f64, Isometry3<f64>)>),
}

#[derive(Debug, Clone)]
struct Link {
    parent: String,
    edge: Edge,
}

/// Transforms between frames over time.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    links: HashMap<String, Link>,
    /// History kept per dynamic edge, seconds before its newest sample.
    pub cache_time: f64,
    /// How far (s) a lookup may hold the newest/oldest sample beyond an edge's history.
    pub extrapolation_limit: f64,
}

impl Default for TfBuffer {
    fn default() -> Self {
        Self::new(10.0, 0.1)
    }
}

impl TfBuffer {
    /// An empty buffer keeping `cache_time` seconds of history.
    pub fn new(cache_time: f64, extrapolation_limit: f64) -> Self {
        Self {
            links: HashMap::new(),
            cache_time,
            extrapolation_limit,
        }
    }

    /// Adds `parent_T_child` valid at `stamp` (seconds); static transforms hold at all times.
    pub fn insert(
        &mut self,
        parent: &str,
        child: &str,
        stamp: f64,
        transform: Isometry3<f64>,
        is_static: bool,
    ) -> Result<(), TfError> {
        let bad = |reason: &str| TfError::BadTransform {
            parent: parent.to_string(),
            child: child.to_string(),
            reason: reason.to_string(),
        };
        if parent == child || parent.is_empty() || child.is_empty() {
            return Err(bad("parent and child must be distinct, non-empty frames"));
        }
        let finite = transform.translation.vector.iter().all(|v| v.is_finite())
            && transform.rotation.coords.iter().all(|v| v.is_finite());
        if !finite || !stamp.is_finite() {
            return Err(bad("non-finite value"));
        }
        let parent = parent.to_string();
        if is_static {
            self.links.insert(
                child.to_string(),
                Link {
                    parent,
                    edge: Edge::Static(transform),
                },
            );
            return Ok(());
        }
        let link = self.links.entry(child.to_string()).or_insert_with(|| Link {
            parent: parent.clone(),
            edge: Edge::Dynamic(VecDeque::new()),
        });
        if link.parent != parent || matches!(link.edge, Edge::Static(_)) {
            // A frame re-parented (or turned dynamic): the new publisher wins, as in tf2.
            *link = Link {
                parent,
                edge: Edge::Dynamic(VecDeque::new()),
            };
        }
        let Edge::Dynamic(hist) = &mut link.edge else {
            unreachable!("made dynamic above")
        };
        match hist.back() {
            Some(&(t, _)) if stamp > t => hist.push_back((stamp, transform)),
            Some(&(t, _)) if stamp == t => {
                hist.pop_back();
                hist.push_back((stamp, transform));
            }
            None => hist.push_back((stamp, transform)),
            Some(_) => {
                let pos = hist.partition_point(|&(t, _)| t < stamp);
                if hist.get(pos).is_some_and(|&(t, _)| t == stamp) {
                    hist[pos] = (stamp, transform);
                } else {
                    hist.insert(pos, (stamp, transform));
                }
            }
        }
        let newest = hist.back().map_or(stamp, |&(t, _)| t);
        while hist.len() > 2
            && hist
                .front()
                .is_some_and(|&(t, _)| t < newest - self.cache_time)
        {
            hist.pop_front();
        }
        Ok(())
    }

    /// True when `frame` appears as a parent or child.
    pub fn has_frame(&self, frame: &str) -> bool {
        self.links.contains_key(frame) || self.links.values().any(|l| l.parent == frame)
    }

    /// Newest time at which every dynamic edge between `target` and `source` has a sample
    /// (`+inf` for an all-static chain); `None` when they are not connected.
    pub fn latest_common_time(&self, target: &str, source: &str) -> Option<f64> {
        let (up_t, up_s) = self.paths(target, source).ok()?;
        let mut t = f64::INFINITY;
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

    /// `target_T_source` at time `stamp`: maps points in `source` coordinates to `target`.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        stamp: f64,
    ) -> Result<Isometry3<f64>, TfError> {
        if target == source {
            return Ok(Isometry3::identity());
        }
        let (up_t, up_s) = self.paths(target, source)?;
        let anc_t_target = self.chain(&up_t, stamp)?;
        let anc_t_source = self.chain(&up_s, stamp)?;
        Ok(anc_t_target.inverse() * anc_t_source)
    }

    /// The frames from `target` and from `source` up to (not including) their common ancestor.
    fn paths(&self, target: &str, source: &str) -> Result<(Vec<String>, Vec<String>), TfError> {
        for f in [target, source] {
            if !self.has_frame(f) {
                return Err(TfError::UnknownFrame(f.to_string()));
            }
        }
        let up = |start: &str| {
            let mut path = vec![start.to_string()];
            let mut cur = start.to_string();
            while let Some(link) = self.links.get(&cur) {
                if path.iter().any(|p| p == &link.parent) || path.len() > 1000 {
                    break; // a cycle from bad input: stop rather than loop forever
                }
                path.push(link.parent.clone());
                cur = link.parent.clone();
            }
            path
        };
        let pt = up(target);
        let ps = up(source);
        let Some((it, is)) = pt
            .iter()
            .enumerate()
            .find_map(|(i, f)| ps.iter().position(|g| g == f).map(|j| (i, j)))
        else {
            return Err(TfError::NotConnected {
                target: target.into(),
                from: source.into(),
            });
        };
        Ok((pt[..it].to_vec(), ps[..is].to_vec()))
    }

    /// Product of edges along `frames` (each frame's edge to its parent), i.e.
    /// `ancestor_T_frames[0]`.
    fn chain(&self, frames: &[String], stamp: f64) -> Result<Isometry3<f64>, TfError> {
        let mut acc = Isometry3::identity();
        for frame in frames.iter().rev() {
            let link = &self.links[frame];
            acc *= self.edge_at(frame, link, stamp)?;
        }
        Ok(acc)
    }

    fn edge_at(&self, child: &str, link: &Link, stamp: f64) -> Result<Isometry3<f64>, TfError> {
        let hist = match &link.edge {
            Edge::Static(t) => return Ok(*t),
            Edge::Dynamic(h) => h,
        };
        let (Some(&(first, first_t)), Some(&(last, last_t))) = (hist.front(), hist.back()) else {
            return Err(TfError::UnknownFrame(child.to_string()));
        };
        let extrapolation = || TfError::Extrapolation {
            parent: link.parent.clone(),
            child: child.to_string(),
            time: stamp,
            first,
            last,
        };
        if stamp >= last {
            return if stamp - last <= self.extrapolation_limit {
                Ok(last_t)
            } else {
                Err(extrapolation())
            };
        }
        if stamp <= first {
            return if first - stamp <= self.extrapolation_limit {
                Ok(first_t)
            } else {
                Err(extrapolation())
            };
        }
        let i = hist.partition_point(|&(t, _)| t <= stamp);
        let (t0, a) = hist[i - 1];
        let (t1, b) = hist[i];
        let s = (stamp - t0) / (t1 - t0);
        Ok(interpolate(&a, &b, s))
    }
}

/// Linear translation / slerp rotation between two poses, `s` in 0..=1.
pub fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let t = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a
        .rotation
        .try_slerp(&b.rotation, s, 1e-9)
        .unwrap_or(if s < 0.5 { a.rotation } else { b.rotation });
    Isometry3::from_parts(Translation3::from(t), r)
}

/// A planar pose `(x, y, yaw)` as a 3D isometry.
pub fn planar(x: f64, y: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, 0.0),
        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
    )
}

/// `(x, y, yaw)` of an isometry, ignoring roll/pitch.
pub fn to_planar(t: &Isometry3<f64>) -> (f64, f64, f64) {
    let (_, _, yaw) = t.rotation.euler_angles();
    (t.translation.x, t.translation.y, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_and_interpolation() {
        let mut tf = TfBuffer::new(10.0, 0.05);
        tf.insert("map", "odom", 0.0, planar(1.0, 0.0, 0.0), false)
            .unwrap();
        tf.insert("map", "odom", 1.0, planar(1.0, 0.0, 0.0), false)
            .unwrap();
        tf.insert("odom", "base_link", 0.0, planar(0.0, 0.0, 0.0), false)
            .unwrap();
        tf.insert(
            "odom",
            "base_link",
            1.0,
            planar(2.0, 0.0, std::f64::consts::FRAC_PI_2),
            false,
        )
        .unwrap();
        tf.insert("base_link", "laser", 0.0, planar(0.5, 0.0, 0.0), true)
            .unwrap();
        let t = tf.lookup("map", "laser", 0.5).unwrap();
        let (x, y, yaw) = to_planar(&t);
        // base at (1+1, 0) yaw 45°, laser 0.5 m ahead.
        let c = std::f64::consts::FRAC_PI_4.cos() * 0.5;
        assert!(
            (x - (2.0 + c)).abs() < 1e-9 && (y - c).abs() < 1e-9,
            "{x} {y}"
        );
        assert!((yaw - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
        // Inverse direction.
        let inv = tf.lookup("laser", "map", 0.5).unwrap();
        assert!((inv * t).translation.vector.norm() < 1e-9);
        // Hold within the limit, fail beyond it.
        assert!(tf.lookup("map", "laser", 1.04).is_ok());
        assert!(matches!(
            tf.lookup("map", "laser", 1.2),
            Err(TfError::Extrapolation { .. })
        ));
        assert!(matches!(
            tf.lookup("map", "nowhere", 0.5),
            Err(TfError::UnknownFrame(_))
        ));
        tf.insert("world", "other", 0.0, planar(0.0, 0.0, 0.0), true)
            .unwrap();
        assert!(matches!(
            tf.lookup("map", "other", 0.5),
            Err(TfError::NotConnected { .. })
        ));
        assert_eq!(tf.latest_common_time("map", "laser"), Some(1.0));
    }

    #[test]
    fn rejects_bad_transforms() {
        let mut tf = TfBuffer::default();
        assert!(tf
            .insert("a", "a", 0.0, planar(0.0, 0.0, 0.0), false)
            .is_err());
        assert!(tf
            .insert("a", "b", f64::NAN, planar(0.0, 0.0, 0.0), false)
            .is_err());
        assert!(tf
            .insert("a", "b", 0.0, planar(f64::NAN, 0.0, 0.0), false)
            .is_err());
    }

    #[test]
    fn out_of_order_samples_are_sorted() {
        let mut tf = TfBuffer::new(10.0, 0.0);
        tf.insert("map", "b", 1.0, planar(1.0, 0.0, 0.0), false)
            .unwrap();
        tf.insert("map", "b", 0.0, planar(0.0, 0.0, 0.0), false)
            .unwrap();
        let x = tf.lookup("map", "b", 0.25).unwrap().translation.x;
        assert!((x - 0.25).abs() < 1e-12);
    }
}
