//! TF on DDS: the broadcaster and the listener (`/tf` dynamic, `/tf_static` one accumulated
//! latched message) around the one pure buffer, [`bimscan_core::tf::TfBuffer`].
//!
//! Convention as tf2: `lookup(target, source, t)` returns the transform that maps points
//! expressed in `source` into `target` (`p_target = T * p_source`). A time of 0 means "the
//! latest time all links of the chain have".

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bimscan_core::pose::from_translation_quaternion;
use bimscan_core::tf::{StampedTransform, TfBuffer, TfConfig};
use bimscan_msgs::geometry_msgs::{Transform, TransformStamped};
use bimscan_msgs::tf2_msgs::TFMessage;
use nalgebra::Isometry3;

use crate::error::RuntimeError;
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
        transform: from_translation_quaternion([tr.x, tr.y, tr.z], [q.x, q.y, q.z, q.w]),
    }
}

/// Converts to a ROS TransformStamped.
pub fn to_msg(t: &StampedTransform) -> TransformStamped {
    let mut m = TransformStamped::default();
    m.header.stamp.sec = t.stamp_ns.div_euclid(1_000_000_000) as i32;
    m.header.stamp.nanosec = t.stamp_ns.rem_euclid(1_000_000_000) as u32;
    m.header.frame_id = t.parent.clone();
    m.child_frame_id = t.child.clone();
    m.transform = Transform::from(&t.transform);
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
    /// Starts listening on `node` with tf2's defaults (10 s of history, no extrapolation).
    pub fn new(node: &Node) -> crate::Result<Self> {
        Self::with_config(node, TfConfig::default())
    }

    /// Starts listening on `node` with a buffer made from `config` (history, frame cap).
    pub fn with_config(node: &Node, config: TfConfig) -> crate::Result<Self> {
        let dynamic = node.create_subscription::<TFMessage>("/tf", Qos::TF)?;
        let statics = node.create_subscription::<TFMessage>("/tf_static", Qos::TF_STATIC)?;
        let buffer = Arc::new(Mutex::new(TfBuffer::new(config)));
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
                .lookup(target, source, time_ns)
                .map_err(|e| RuntimeError::Tf(e.to_string()));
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
