//! TF: a transform buffer with time lookup (interpolation), plus the DDS broadcaster and
//! listener (`/tf` dynamic, `/tf_static` one accumulated latched message).
//!
//! Convention as tf2: `lookup(target, source, t)` returns the transform that maps points
//! expressed in `source` into `target` (`p_target = T * p_source`). A time of 0 means "the
//! latest time all links of the chain have".

use std::collections::{BTreeMap, HashMap};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::error::{Result, RuntimeError};

/// One transform `parent <- child` at a time (nanoseconds of ROS time).
#[derive(Debug, Clone, PartialEq)]
pub struct StampedTransform {
    /// Parent frame (`header.frame_id`).
    pub parent: String,
    /// Child frame (`child_frame_id`).
    pub child: String,
    /// Stamp in ns.
    pub stamp_ns: i64,
    /// Pose of the child in the parent.
    pub transform: Isometry3<f64>,
}

#[derive(Debug, Clone)]
struct Link {
    parent: String,
    is_static: bool,
    samples: BTreeMap<i64, Isometry3<f64>>,
}

/// A buffer of transforms with a bounded history per dynamic link.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    links: HashMap<String, Link>,
    cache_ns: i64,
}

impl Default for TfBuffer {
    fn default() -> Self {
        Self::new(10.0)
    }
}

fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let t = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a
        .rotation
        .try_slerp(&b.rotation, s, 1e-9)
        .unwrap_or(if s < 0.5 { a.rotation } else { b.rotation });
    Isometry3::from_parts(Translation3::from(t), r)
}

impl TfBuffer {
    /// A buffer keeping `cache_seconds` of history per dynamic link.
    pub fn new(cache_seconds: f64) -> Self {
        TfBuffer {
            links: HashMap::new(),
            cache_ns: (cache_seconds * 1e9) as i64,
        }
    }

    /// Adds a transform. A frame has one parent: a new parent replaces the old link (tf2
    /// warns about this; so do we).
    pub fn insert(&mut self, t: StampedTransform, is_static: bool) -> Result<()> {
        if t.parent == t.child {
            return Err(RuntimeError::Tf(format!(
                "frame {} cannot be its own parent",
                t.child
            )));
        }
        let finite = t.transform.translation.vector.iter().all(|v| v.is_finite())
            && t.transform.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(RuntimeError::Tf(format!(
                "{} -> {}: transform is not finite",
                t.parent, t.child
            )));
        }
        let link = self.links.entry(t.child.clone()).or_insert_with(|| Link {
            parent: t.parent.clone(),
            is_static,
            samples: BTreeMap::new(),
        });
        if link.parent != t.parent || link.is_static != is_static {
            tracing::warn!(
                "TF: frame {} re-parented from {} to {}",
                t.child,
                link.parent,
                t.parent
            );
            link.parent = t.parent.clone();
            link.is_static = is_static;
            link.samples.clear();
        }
        if is_static {
            link.samples.clear();
        }
        link.samples.insert(t.stamp_ns, t.transform);
        if !is_static {
            let newest = *link.samples.keys().next_back().unwrap_or(&t.stamp_ns);
            let cutoff = newest - self.cache_ns;
            link.samples = link.samples.split_off(&cutoff);
        }
        Ok(())
    }

    /// Known frames.
    pub fn frames(&self) -> Vec<String> {
        let mut f: Vec<String> = self.links.keys().cloned().collect();
        f.extend(self.links.values().map(|l| l.parent.clone()));
        f.sort();
        f.dedup();
        f
    }

    /// Chain from `frame` up to its root: `[frame, parent, ..., root]`.
    fn chain(&self, frame: &str) -> Result<Vec<String>> {
        let mut out = vec![frame.to_string()];
        let mut cur = frame;
        while let Some(l) = self.links.get(cur) {
            if out.contains(&l.parent) {
                return Err(RuntimeError::Tf(format!(
                    "loop in the TF tree at {}",
                    l.parent
                )));
            }
            out.push(l.parent.clone());
            cur = &l.parent;
        }
        Ok(out)
    }

    fn link_range(&self, child: &str) -> Option<(i64, i64)> {
        let l = self.links.get(child)?;
        if l.is_static {
            return None;
        }
        Some((*l.samples.keys().next()?, *l.samples.keys().next_back()?))
    }

    fn link_at(&self, child: &str, t: i64) -> Result<Isometry3<f64>> {
        let l = &self.links[child];
        if l.is_static {
            return Ok(*l.samples.values().next().expect("static link has a sample"));
        }
        if let Some(x) = l.samples.get(&t) {
            return Ok(*x);
        }
        let before = l.samples.range(..t).next_back();
        let after = l.samples.range(t..).next();
        match (before, after) {
            (Some((ta, a)), Some((tb, b))) => {
                Ok(interpolate(a, b, (t - ta) as f64 / (tb - ta) as f64))
            }
            _ => {
                let (lo, hi) = self.link_range(child).unwrap_or((0, 0));
                Err(RuntimeError::Tf(format!(
                    "{} -> {child}: time {:.3} s is outside the buffered [{:.3}, {:.3}] s \
                     (extrapolation refused)",
                    l.parent,
                    t as f64 * 1e-9,
                    lo as f64 * 1e-9,
                    hi as f64 * 1e-9
                )))
            }
        }
    }

    /// The transform mapping points in `source` into `target` at `time_ns` (0: latest common).
    pub fn lookup(&self, target: &str, source: &str, time_ns: i64) -> Result<Isometry3<f64>> {
        if target == source {
            return Ok(Isometry3::identity());
        }
        let up_s = self.chain(source)?;
        let up_t = self.chain(target)?;
        let Some((is, common)) = up_s.iter().enumerate().find(|(_, f)| up_t.contains(f)) else {
            return Err(RuntimeError::Tf(format!(
                "{source} and {target} are not connected (known frames: {:?})",
                self.frames()
            )));
        };
        let it = up_t.iter().position(|f| f == common).unwrap_or(0);
        let links: Vec<&String> = up_s[..is].iter().chain(up_t[..it].iter()).collect();
        let t = if time_ns == 0 {
            links
                .iter()
                .filter_map(|c| self.link_range(c).map(|r| r.1))
                .min()
                .unwrap_or(0)
        } else {
            time_ns
        };
        let mut source_in_common = Isometry3::identity();
        for child in &up_s[..is] {
            source_in_common = self.link_at(child, t)? * source_in_common;
        }
        let mut target_in_common = Isometry3::identity();
        for child in &up_t[..it] {
            target_in_common = self.link_at(child, t)? * target_in_common;
        }
        Ok(target_in_common.inverse() * source_in_common)
    }
}

/// Builds an isometry from ROS translation and quaternion (x, y, z, w) fields.
pub fn isometry(t: [f64; 3], q: [f64; 4]) -> Isometry3<f64> {
    let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]));
    Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), rot)
}

// ---------------------------------------------------------------------------------------------
// DDS side: broadcaster and listener.

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bimscan_msgs::geometry_msgs::{Quaternion, Transform, TransformStamped, Vector3};
use bimscan_msgs::tf2_msgs::TFMessage;

use crate::node::{Node, Publisher};
use crate::Qos;

fn stamp_ns(t: &TransformStamped) -> i64 {
    t.header.stamp.sec as i64 * 1_000_000_000 + t.header.stamp.nanosec as i64
}

/// Converts a ROS TransformStamped to the buffer's form.
pub fn from_msg(t: &TransformStamped) -> StampedTransform {
    let tr = &t.transform.translation;
    let q = &t.transform.rotation;
    StampedTransform {
        parent: t.header.frame_id.trim_start_matches('/').to_string(),
        child: t.child_frame_id.trim_start_matches('/').to_string(),
        stamp_ns: stamp_ns(t),
        transform: isometry([tr.x, tr.y, tr.z], [q.x, q.y, q.z, q.w]),
    }
}

/// Converts to a ROS TransformStamped.
pub fn to_msg(t: &StampedTransform) -> TransformStamped {
    let mut m = TransformStamped::default();
    m.header.stamp.sec = t.stamp_ns.div_euclid(1_000_000_000) as i32;
    m.header.stamp.nanosec = t.stamp_ns.rem_euclid(1_000_000_000) as u32;
    m.header.frame_id = t.parent.clone();
    m.child_frame_id = t.child.clone();
    let v = t.transform.translation.vector;
    let q = t.transform.rotation.coords; // (i, j, k, w)
    m.transform = Transform {
        translation: Vector3 {
            x: v.x,
            y: v.y,
            z: v.z,
        },
        rotation: Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        },
    };
    m
}

/// Publishes `/tf` and `/tf_static`. Static transforms accumulate into ONE latched
/// TFMessage (depth 1): each [`TfBroadcaster::send_static`] republishes the whole set, with a
/// newer transform for the same child replacing the old one, as tf2's static broadcaster.
pub struct TfBroadcaster {
    dynamic: Publisher<TFMessage>,
    static_pub: Publisher<TFMessage>,
    statics: Mutex<Vec<TransformStamped>>,
}

impl TfBroadcaster {
    /// Creates the two publishers on `node`.
    pub fn new(node: &Node) -> crate::Result<Self> {
        Ok(TfBroadcaster {
            dynamic: node.create_publisher("/tf", Qos::TF)?,
            static_pub: node.create_publisher("/tf_static", Qos::TF_STATIC)?,
            statics: Mutex::new(Vec::new()),
        })
    }

    /// Publishes dynamic transforms on `/tf`.
    pub fn send(&self, transforms: Vec<TransformStamped>) -> crate::Result<()> {
        self.dynamic.publish(TFMessage { transforms })
    }

    /// Adds (or replaces, by child frame) static transforms and republishes the whole set.
    pub fn send_static(&self, transforms: Vec<TransformStamped>) -> crate::Result<()> {
        let mut all = self.statics.lock().unwrap_or_else(|e| e.into_inner());
        for t in transforms {
            all.retain(|o| o.child_frame_id != t.child_frame_id);
            all.push(t);
        }
        self.static_pub.publish(TFMessage {
            transforms: all.clone(),
        })
    }
}

/// Subscribes `/tf` and `/tf_static` and keeps a [`TfBuffer`] filled on a background thread.
pub struct TfListener {
    buffer: Arc<Mutex<TfBuffer>>,
}

impl TfListener {
    /// Starts listening on `node` (10 s of history).
    pub fn new(node: &Node) -> crate::Result<Self> {
        let dynamic = node.create_subscription::<TFMessage>("/tf", Qos::TF)?;
        let statics = node.create_subscription::<TFMessage>("/tf_static", Qos::TF_STATIC)?;
        let buffer = Arc::new(Mutex::new(TfBuffer::new(10.0)));
        let b = buffer.clone();
        let stop = node.stop_flag();
        let t = std::thread::Builder::new()
            .name("tf listener".into())
            .spawn(move || {
                while !stop.load(Ordering::SeqCst) && !crate::shutdown::shutdown_requested() {
                    let mut got = false;
                    for (sub, is_static) in [(&statics, true), (&dynamic, false)] {
                        while let Ok(Some(msg)) = sub.take() {
                            got = true;
                            let mut buf = b.lock().unwrap_or_else(|e| e.into_inner());
                            for t in &msg.transforms {
                                if let Err(e) = buf.insert(from_msg(t), is_static) {
                                    tracing::warn!("TF: dropped a transform: {e}");
                                }
                            }
                        }
                    }
                    if !got {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                }
            })
            .map_err(|e| crate::RuntimeError::create("tf thread", e))?;
        node.register_thread(t);
        Ok(TfListener { buffer })
    }

    /// Looks up `target <- source` at `time_ns` (0: latest), waiting up to `timeout` for the
    /// transforms to arrive.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        time_ns: i64,
        timeout: Duration,
    ) -> crate::Result<Isometry3<f64>> {
        let end = Instant::now() + timeout;
        loop {
            let r = self
                .buffer
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .lookup(target, source, time_ns);
            match r {
                Ok(t) => return Ok(t),
                Err(e) if Instant::now() >= end || crate::shutdown::shutdown_requested() => {
                    return Err(e)
                }
                Err(_) => std::thread::sleep(Duration::from_millis(10)),
            }
        }
    }

    /// A copy of the current buffer.
    pub fn snapshot(&self) -> TfBuffer {
        self.buffer
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};

    fn tr(parent: &str, child: &str, ns: i64, x: f64, y: f64, yaw: f64) -> StampedTransform {
        StampedTransform {
            parent: parent.into(),
            child: child.into(),
            stamp_ns: ns,
            transform: Isometry3::new(Vector3::new(x, y, 0.0), Vector3::new(0.0, 0.0, yaw)),
        }
    }

    #[test]
    fn chain_lookup_with_interpolation() {
        let mut b = TfBuffer::new(10.0);
        b.insert(tr("map", "odom", 0, 1.0, 0.0, 0.0), true).unwrap();
        b.insert(tr("odom", "base_link", 1_000_000_000, 0.0, 0.0, 0.0), false)
            .unwrap();
        b.insert(
            tr(
                "odom",
                "base_link",
                3_000_000_000,
                2.0,
                0.0,
                std::f64::consts::FRAC_PI_2,
            ),
            false,
        )
        .unwrap();
        b.insert(tr("base_link", "laser", 0, 0.3, 0.0, 0.0), true)
            .unwrap();
        // halfway: base at x=1, yaw 45 deg; laser 0.3 ahead along the heading
        let t = b.lookup("map", "laser", 2_000_000_000).unwrap();
        let p = t * Point3::origin();
        let h = std::f64::consts::FRAC_PI_4;
        assert!((p.x - (1.0 + 1.0 + 0.3 * h.cos())).abs() < 1e-9, "{p}");
        assert!((p.y - 0.3 * h.sin()).abs() < 1e-9, "{p}");
        // inverse direction
        let back = b.lookup("laser", "map", 2_000_000_000).unwrap();
        assert!(
            ((back * t) * Point3::new(1.0, 2.0, 3.0) - Point3::new(1.0, 2.0, 3.0)).norm() < 1e-9
        );
        // latest = 3 s
        let latest = b.lookup("map", "base_link", 0).unwrap() * Point3::origin();
        assert!((latest.x - 3.0).abs() < 1e-9);
        // extrapolation refused, disconnected frames named
        let e = b
            .lookup("map", "laser", 5_000_000_000)
            .unwrap_err()
            .to_string();
        assert!(e.contains("extrapolation"), "{e}");
        let e = b.lookup("map", "camera", 0).unwrap_err().to_string();
        assert!(e.contains("camera") && e.contains("not connected"), "{e}");
    }

    #[test]
    fn history_is_bounded_and_bad_input_refused() {
        let mut b = TfBuffer::new(1.0);
        for i in 0..100 {
            b.insert(
                tr("odom", "base", i * 100_000_000, i as f64, 0.0, 0.0),
                false,
            )
            .unwrap();
        }
        assert!(b.lookup("odom", "base", 100_000_000).is_err());
        assert!(b.lookup("odom", "base", 9_500_000_000).is_ok());
        let mut bad = tr("a", "b", 0, f64::NAN, 0.0, 0.0);
        assert!(b.insert(bad.clone(), false).is_err());
        bad.parent = "b".into();
        assert!(b.insert(bad, false).is_err());
    }
}
