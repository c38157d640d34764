//! The node: names, parameters, DDS context, spinner, publishers and subscriptions.

use std::collections::BTreeSet;
use std::net::{IpAddr, Ipv4Addr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use bimscan_msgs::RosMessage;
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::{Context, MessageInfo, Name, NodeName, NodeOptions, QosProfile, ServiceMapping};
use serde::{de::DeserializeOwned, Serialize};

use crate::args::RosArgs;
use crate::error::{Result, RuntimeError};
use crate::names;
use crate::params::{to_ros2, Params};
use crate::qos;
use crate::settings::{parse_service_mapping, DdsSettings, DiscoveryRange};
use crate::shutdown;
use crate::wire::message_type_name;
use bimscan_core::params::ParamValue;

/// A local endpoint the QoS watchdog compares with remote ones.
#[derive(Clone)]
pub(crate) struct LocalEndpoint {
    pub dds_topic: String,
    pub qos: QosProfile,
    pub is_writer: bool,
}

/// Builds a [`Node`] with explicit settings (tests, tools); [`Node::from_args`] is the usual way.
pub struct NodeBuilder {
    default_name: String,
    args: RosArgs,
    namespace: Option<String>,
    settings: Option<DdsSettings>,
    domain_id: Option<u16>,
    service_mapping: Option<ServiceMapping>,
    socket_buffer_bytes: Option<usize>,
    parameter_services: bool,
    logging: bool,
}

impl NodeBuilder {
    /// A node called `default_name` (a `-r __node:=` remap still wins).
    pub fn new(default_name: &str) -> Self {
        NodeBuilder {
            default_name: default_name.into(),
            args: RosArgs::default(),
            namespace: None,
            settings: None,
            domain_id: None,
            service_mapping: None,
            socket_buffer_bytes: None,
            parameter_services: true,
            logging: true,
        }
    }
    /// Uses this command line.
    pub fn args(mut self, args: RosArgs) -> Self {
        self.args = args;
        self
    }
    /// Default namespace (a `-r __ns:=` remap still wins).
    pub fn namespace(mut self, ns: &str) -> Self {
        self.namespace = Some(ns.into());
        self
    }
    /// Overrides `ROS_DOMAIN_ID`.
    pub fn domain_id(mut self, id: u16) -> Self {
        self.domain_id = Some(id);
        self
    }
    /// Overrides the service mapping from the environment and parameters.
    pub fn service_mapping(mut self, m: ServiceMapping) -> Self {
        self.service_mapping = Some(m);
        self
    }
    /// Overrides the socket buffer request.
    pub fn socket_buffer_bytes(mut self, bytes: usize) -> Self {
        self.socket_buffer_bytes = Some(bytes);
        self
    }
    /// Uses these settings instead of reading the environment.
    pub fn settings(mut self, s: DdsSettings) -> Self {
        self.settings = Some(s);
        self
    }
    /// Starts ros2-client's rcl_interfaces parameter services (default on).
    pub fn parameter_services(mut self, on: bool) -> Self {
        self.parameter_services = on;
        self
    }
    /// Installs the stdout/rosout logger (default on).
    pub fn logging(mut self, on: bool) -> Self {
        self.logging = on;
        self
    }

    /// Creates the node: checks the network namespace, reads the parameters the runtime owns
    /// (`use_sim_time`, `service_mapping`), joins the DDS domain and starts the spinner.
    pub fn build(self) -> Result<Node> {
        let args = self.args;
        let name = args.node_name.clone().unwrap_or(self.default_name);
        names::check_node_name(&name)?;
        let namespace = names::normalize_namespace(
            args.namespace
                .as_deref()
                .or(self.namespace.as_deref())
                .unwrap_or("/"),
        )?;
        let fqn = names::node_fqn(&namespace, &name);
        if self.logging {
            crate::logging::init(args.log_level_for(&name), !args.disable_stdout);
        }
        let mut params = Params::load(&args, &fqn, &name)?;
        let use_sim_time = params.get("use_sim_time", false)?;
        let mut settings = match self.settings {
            Some(s) => s,
            None => DdsSettings::from_env()?,
        };
        if let Some(d) = self.domain_id {
            settings.domain_id = d;
        }
        if let Some(b) = self.socket_buffer_bytes {
            settings.socket_buffer_bytes = b;
        }
        if params.is_given("service_mapping") {
            let text: String = params.get("service_mapping", String::new())?;
            settings.service_mapping =
                parse_service_mapping(&text).map_err(|message| RuntimeError::Param {
                    name: "service_mapping".into(),
                    message,
                })?;
        } else {
            let current = match settings.service_mapping {
                ServiceMapping::Cyclone => "cyclone",
                _ => "enhanced",
            };
            params.get("service_mapping", current.to_string())?;
        }
        if let Some(m) = self.service_mapping {
            settings.service_mapping = m;
        }

        crate::netns::netns_guard()?;
        warn_if_kernel_caps_buffers(settings.socket_buffer_bytes);
        shutdown::install_signal_handlers();

        let mut dpb = DomainParticipantBuilder::new(settings.domain_id)
            .socket_receive_buffer_size(settings.socket_buffer_bytes)
            .socket_send_buffer_size(settings.socket_buffer_bytes);
        if settings.discovery == DiscoveryRange::Localhost {
            dpb = dpb.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        let dp = dpb
            .build()
            .map_err(|e| RuntimeError::create("DDS participant", e))?;
        let ctx = Context::from_domain_participant(dp)
            .map_err(|e| RuntimeError::create("ROS 2 context", e))?;
        let options = NodeOptions::new()
            .enable_rosout(false)
            .start_parameter_services(self.parameter_services)
            .allow_undeclared_parameters(true)
            .declare_parameter(
                "use_sim_time",
                ros2_client::ParameterValue::Boolean(use_sim_time),
            );
        let node_name = NodeName::new(&namespace, &name).map_err(|e| RuntimeError::Name {
            name: fqn.clone(),
            message: format!("{e:?}"),
        })?;
        let mut raw = ctx
            .new_node(node_name, options)
            .map_err(|e| RuntimeError::create(&fqn, e))?;
        let spinner = raw
            .spinner()
            .map_err(|e| RuntimeError::create("spinner", e))?;
        let spin_thread = std::thread::Builder::new()
            .name(format!("spin {fqn}"))
            .spawn(move || {
                if let Err(e) = smol::block_on(spinner.spin()) {
                    tracing::error!("spinner stopped: {e:?}");
                }
            })
            .map_err(|e| RuntimeError::create("spinner thread", e))?;

        let rosout_topic = ctx.get_rosout_topic();
        let rosout = raw
            .create_publisher::<ros2_client::Log>(&rosout_topic, Some(crate::Qos::ROSOUT))
            .map_err(|e| RuntimeError::create("/rosout publisher", e))?;
        if !args.disable_rosout {
            crate::logging::attach_rosout(rosout, fqn.trim_start_matches('/').replace('/', "."));
        }

        let endpoints = Arc::new(Mutex::new(Vec::<LocalEndpoint>::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let watchdog = spawn_qos_watchdog(ctx.clone(), endpoints.clone(), stop.clone());
        tracing::info!(
            "node {fqn} up: domain {}, discovery {:?}, service mapping {:?}, socket buffers {} B{}",
            settings.domain_id,
            settings.discovery,
            settings.service_mapping,
            settings.socket_buffer_bytes,
            if use_sim_time { ", use_sim_time" } else { "" }
        );
        Ok(Node {
            name,
            namespace,
            fqn,
            args,
            settings,
            use_sim_time,
            params: Mutex::new(params),
            ctx,
            raw: Mutex::new(Some(raw)),
            endpoints,
            stop,
            threads: Mutex::new(vec![spin_thread, watchdog]),
        })
    }
}

/// Says once what a deployment must set when the kernel caps the socket buffers below the
/// request (RustDDS loses big samples silently when the receive buffer overflows).
fn warn_if_kernel_caps_buffers(requested: usize) {
    let read = |p: &str| {
        std::fs::read_to_string(p)
            .ok()
            .and_then(|s| s.trim().parse::<usize>().ok())
    };
    if let (Some(r), Some(w)) = (
        read("/proc/sys/net/core/rmem_max"),
        read("/proc/sys/net/core/wmem_max"),
    ) {
        if r < requested || w < requested {
            tracing::warn!(
                "kernel caps UDP socket buffers at rmem_max={r} wmem_max={w} B (requested \
                 {requested}); samples above a few MB may be lost: set `sysctl -w \
                 net.core.rmem_max={requested} net.core.wmem_max={requested}` on the host"
            );
        }
    }
}

/// Logs loudly (once per pair) when a remote endpoint on one of our topics has a QoS that
/// cannot match ours: DDS then silently delivers nothing.
fn spawn_qos_watchdog(
    ctx: Context,
    endpoints: Arc<Mutex<Vec<LocalEndpoint>>>,
    stop: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut reported = BTreeSet::new();
        while !stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(250));
            let locals = endpoints.lock().map(|e| e.clone()).unwrap_or_default();
            if locals.is_empty() {
                continue;
            }
            let dp = ctx.domain_participant();
            let writers = dp.discovered_writers();
            let readers = dp.discovered_readers();
            for local in &locals {
                if local.is_writer {
                    for r in &readers {
                        let t = &r.subscription_topic_data;
                        if t.topic_name() != &local.dds_topic {
                            continue;
                        }
                        let remote: QosProfile = (&t.qos()).into();
                        if let Some(why) = qos::incompatibility(&local.qos, &remote) {
                            let key = format!("{:?}{}", t.key(), local.dds_topic);
                            if reported.insert(key) {
                                tracing::error!(
                                    "QoS INCOMPATIBLE on {}: our writer offers {}, a remote reader \
                                     requests {}: {why}. Nothing will be delivered to it.",
                                    local.dds_topic,
                                    qos::describe(&local.qos),
                                    qos::describe(&remote)
                                );
                            }
                        }
                    }
                } else {
                    for w in &writers {
                        let t = &w.publication_topic_data;
                        if t.topic_name != local.dds_topic {
                            continue;
                        }
                        let remote: QosProfile = (&t.qos()).into();
                        if let Some(why) = qos::incompatibility(&remote, &local.qos) {
                            let key = format!("{:?}{}", t.key, local.dds_topic);
                            if reported.insert(key) {
                                tracing::error!(
                                    "QoS INCOMPATIBLE on {}: our reader requests {}, a remote \
                                     writer offers {}: {why}. Its samples will not arrive.",
                                    local.dds_topic,
                                    qos::describe(&local.qos),
                                    qos::describe(&remote)
                                );
                            }
                        }
                    }
                }
            }
        }
    })
}

/// A ROS 2 node on ros2-client. See the crate documentation for a usage guide.
pub struct Node {
    name: String,
    namespace: String,
    fqn: String,
    args: RosArgs,
    settings: DdsSettings,
    use_sim_time: bool,
    params: Mutex<Params>,
    ctx: Context,
    raw: Mutex<Option<ros2_client::Node>>,
    endpoints: Arc<Mutex<Vec<LocalEndpoint>>>,
    stop: Arc<AtomicBool>,
    threads: Mutex<Vec<JoinHandle<()>>>,
}

impl Node {
    /// Creates node `default_name` from `std::env::args()` (`--ros-args`) and the environment.
    pub fn from_args(default_name: &str) -> Result<Node> {
        NodeBuilder::new(default_name)
            .args(RosArgs::from_env()?)
            .build()
    }

    /// Base name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Namespace (`/` for the root).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }
    /// Fully qualified name `/ns/name`.
    pub fn fqn(&self) -> &str {
        &self.fqn
    }
    /// The parsed command line (user arguments are in `user_args`).
    pub fn args(&self) -> &RosArgs {
        &self.args
    }
    /// The DDS settings in use.
    pub fn settings(&self) -> &DdsSettings {
        &self.settings
    }
    /// The service mapping every service and action of this node uses.
    pub fn service_mapping(&self) -> ServiceMapping {
        self.settings.service_mapping
    }
    /// `use_sim_time` parameter.
    pub fn use_sim_time(&self) -> bool {
        self.use_sim_time
    }
    /// The ros2-client context (graph queries, raw DDS access).
    pub fn context(&self) -> &Context {
        &self.ctx
    }

    /// Runs `f` on the underlying ros2-client node (for what the wrapper does not cover).
    pub fn with_raw<R>(&self, f: impl FnOnce(&mut ros2_client::Node) -> R) -> R {
        let mut raw = self.raw.lock().unwrap_or_else(|e| e.into_inner());
        f(raw
            .as_mut()
            .expect("the ros2-client node lives until Node is dropped"))
    }

    /// Reads the node's parameters into `P` through the bridge ([`bimscan_core::params`]) and
    /// fails on names `P` does not know: `P` is all of the node's parameters (besides the
    /// runtime's own `use_sim_time` and `service_mapping`).
    pub fn params<P: DeserializeOwned + Serialize>(&self) -> Result<P> {
        let p = self.read_params()?;
        self.finish_params()?;
        Ok(p)
    }

    /// Reads the parameters `P` knows, leaving the others for further reads; call
    /// [`Node::finish_params`] after the last one.
    pub fn read_params<P: DeserializeOwned + Serialize>(&self) -> Result<P> {
        self.params.lock().unwrap_or_else(|e| e.into_inner()).read()
    }

    /// Reads one parameter (call [`Node::finish_params`] after the last one).
    pub fn param<T: DeserializeOwned + Serialize>(&self, name: &str, default: T) -> Result<T> {
        self.params
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(name, default)
    }

    /// Reads one parameter that must lie in `[min, max]`.
    pub fn param_in_range<T>(&self, name: &str, default: T, min: T, max: T) -> Result<T>
    where
        T: DeserializeOwned + Serialize + PartialOrd + std::fmt::Display + Copy,
    {
        self.params
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get_in_range(name, default, min, max)
    }

    /// Reads one parameter with a custom check.
    pub fn param_checked<T: DeserializeOwned + Serialize>(
        &self,
        name: &str,
        default: T,
        check: impl FnOnce(&T) -> Result<(), String>,
    ) -> Result<T> {
        self.params
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get_checked(name, default, check)
    }

    /// Fails naming every given parameter the node never read.
    pub fn finish_params(&self) -> Result<()> {
        let p = self.params.lock().unwrap_or_else(|e| e.into_inner());
        p.finish()?;
        self.publish_declared(&p);
        Ok(())
    }

    /// The effective parameter values read so far.
    pub fn declared_params(&self) -> Vec<(String, ParamValue)> {
        let p = self.params.lock().unwrap_or_else(|e| e.into_inner());
        p.declared()
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect()
    }

    fn publish_declared(&self, p: &Params) {
        self.with_raw(|raw| {
            for (name, v) in p.declared() {
                if let Err(e) = raw.set_parameter(name, to_ros2(v)) {
                    tracing::debug!("parameter service: cannot set {name}: {e}");
                }
            }
        })
    }

    /// Resolves and remaps a topic or service name: `scan` -> `/ns/scan`, `~/x` ->
    /// `/ns/node/x`, then the `-r` rules.
    pub fn resolve(&self, name: &str) -> Result<String> {
        names::resolve_remapped(name, &self.namespace, &self.name, &self.args.remaps)
    }

    pub(crate) fn ros_name(&self, name: &str) -> Result<(String, Name)> {
        let full = self.resolve(name)?;
        let n = Name::parse(&full).map_err(|e| RuntimeError::Name {
            name: full.clone(),
            message: format!("{e:?}"),
        })?;
        Ok((full, n))
    }

    pub(crate) fn watch(&self, dds_topic: String, qos: &QosProfile, is_writer: bool) {
        if let Ok(mut e) = self.endpoints.lock() {
            e.push(LocalEndpoint {
                dds_topic,
                qos: qos.clone(),
                is_writer,
            });
        }
    }

    /// Creates a publisher of `T` on `topic` with one of the [`crate::Qos`] presets.
    pub fn create_publisher<T: RosMessage>(
        &self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Publisher<T>> {
        self.create_publisher_typed(topic, T::TYPE_NAME, qos)
    }

    /// Like [`Node::create_publisher`] with an explicit ROS type name (for types that are
    /// serde-compatible but not generated, e.g. in tests).
    pub fn create_publisher_typed<T: Serialize>(
        &self,
        topic: &str,
        type_name: &str,
        qos: QosProfile,
    ) -> Result<Publisher<T>> {
        let (full, name) = self.ros_name(topic)?;
        let type_name = message_type_name(type_name)?;
        let inner = self.with_raw(|raw| {
            let t = raw
                .create_topic(&name, type_name, &qos)
                .map_err(|e| RuntimeError::create(format!("topic {full}"), e))?;
            raw.create_publisher::<T>(&t, Some(qos.clone()))
                .map_err(|e| RuntimeError::create(format!("publisher {full}"), e))
        })?;
        self.watch(dds_topic(&full), &qos, true);
        Ok(Publisher { inner, topic: full })
    }

    /// Creates a subscription of `T` on `topic` with one of the [`crate::Qos`] presets.
    pub fn create_subscription<T: RosMessage + 'static>(
        &self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Subscription<T>> {
        self.create_subscription_typed(topic, T::TYPE_NAME, qos)
    }

    /// Like [`Node::create_subscription`] with an explicit ROS type name.
    pub fn create_subscription_typed<T: DeserializeOwned + 'static>(
        &self,
        topic: &str,
        type_name: &str,
        qos: QosProfile,
    ) -> Result<Subscription<T>> {
        let (full, name) = self.ros_name(topic)?;
        let type_name = message_type_name(type_name)?;
        let inner = self.with_raw(|raw| {
            let t = raw
                .create_topic(&name, type_name, &qos)
                .map_err(|e| RuntimeError::create(format!("topic {full}"), e))?;
            raw.create_subscription::<T>(&t, Some(qos.clone()))
                .map_err(|e| RuntimeError::create(format!("subscription {full}"), e))
        })?;
        self.watch(dds_topic(&full), &qos, false);
        Ok(Subscription { inner, topic: full })
    }

    /// Current ROS time in nanoseconds: `/clock` when `use_sim_time`, else the system clock.
    pub fn now_nanos(&self) -> i64 {
        self.with_raw(|raw| raw.time_now().to_nanos())
    }

    /// Current ROS time as `(sec, nanosec)` for a `builtin_interfaces/Time` stamp.
    pub fn now_stamp(&self) -> (i32, u32) {
        let n = self.now_nanos();
        (
            n.div_euclid(1_000_000_000) as i32,
            n.rem_euclid(1_000_000_000) as u32,
        )
    }

    /// Number of matched remote subscriptions of `publisher`.
    pub fn subscription_count<T: Serialize>(&self, publisher: &Publisher<T>) -> usize {
        self.with_raw(|raw| publisher.inner.get_subscription_count(raw))
    }

    /// Number of matched remote publishers of `subscription`.
    pub fn publisher_count<T: 'static>(&self, subscription: &Subscription<T>) -> usize {
        self.with_raw(|raw| subscription.inner.get_publisher_count(raw))
    }

    /// Waits until `publisher` has at least `n` subscribers; false on timeout or shutdown.
    pub fn wait_for_subscribers<T: Serialize>(
        &self,
        publisher: &Publisher<T>,
        n: usize,
        timeout: Duration,
    ) -> bool {
        let end = Instant::now() + timeout;
        while self.subscription_count(publisher) < n {
            if Instant::now() >= end || !shutdown::sleep_unless_shutdown(Duration::from_millis(20))
            {
                return false;
            }
        }
        true
    }

    /// Waits until `subscription` sees at least `n` publishers; false on timeout or shutdown.
    pub fn wait_for_publishers<T: 'static>(
        &self,
        subscription: &Subscription<T>,
        n: usize,
        timeout: Duration,
    ) -> bool {
        let end = Instant::now() + timeout;
        while self.publisher_count(subscription) < n {
            if Instant::now() >= end || !shutdown::sleep_unless_shutdown(Duration::from_millis(20))
            {
                return false;
            }
        }
        true
    }

    /// False once SIGINT/SIGTERM arrived.
    pub fn ok(&self) -> bool {
        !shutdown::shutdown_requested()
    }

    /// Blocks until SIGINT/SIGTERM (for nodes whose work runs in service/timer threads).
    pub fn spin_until_shutdown(&self) {
        while shutdown::sleep_unless_shutdown(Duration::from_millis(100)) {}
        tracing::info!("{}: shutting down", self.fqn);
    }

    pub(crate) fn register_thread(&self, t: JoinHandle<()>) {
        if let Ok(mut v) = self.threads.lock() {
            v.push(t);
        }
    }

    pub(crate) fn stop_flag(&self) -> Arc<AtomicBool> {
        self.stop.clone()
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        crate::logging::detach_rosout();
        // Dropping the ros2-client node stops its spinner; then the threads can be joined.
        drop(self.raw.lock().unwrap_or_else(|e| e.into_inner()).take());
        let threads = std::mem::take(&mut *self.threads.lock().unwrap_or_else(|e| e.into_inner()));
        for t in threads {
            let _ = t.join();
        }
    }
}

/// The DDS topic name of a resolved ROS topic: `/map` -> `rt/map`.
pub fn dds_topic(full: &str) -> String {
    format!("rt{full}")
}

/// A typed publisher.
pub struct Publisher<T: Serialize> {
    pub(crate) inner: ros2_client::Publisher<T>,
    topic: String,
}

impl<T: Serialize> Publisher<T> {
    /// Publishes one message.
    pub fn publish(&self, msg: T) -> Result<()> {
        self.inner.publish(msg).map_err(|e| RuntimeError::Write {
            topic: self.topic.clone(),
            message: e.to_string(),
        })
    }
    /// The resolved topic name.
    pub fn topic(&self) -> &str {
        &self.topic
    }
}

/// A typed subscription.
pub struct Subscription<T> {
    pub(crate) inner: ros2_client::Subscription<T>,
    topic: String,
}

impl<T: DeserializeOwned + 'static> Subscription<T> {
    /// Takes one waiting message, if any.
    pub fn take(&self) -> Result<Option<T>> {
        Ok(self.take_with_info()?.map(|(m, _)| m))
    }

    /// Takes one waiting message with its metadata (source timestamp, sequence number).
    pub fn take_with_info(&self) -> Result<Option<(T, MessageInfo)>> {
        self.inner.take().map_err(|e| RuntimeError::Read {
            topic: self.topic.clone(),
            message: e.to_string(),
        })
    }

    /// Waits up to `timeout` for a message; `None` on timeout or shutdown.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<T>> {
        Ok(self.recv_timeout_with_info(timeout)?.map(|(m, _)| m))
    }

    /// Like [`Subscription::recv_timeout`] with the metadata.
    pub fn recv_timeout_with_info(&self, timeout: Duration) -> Result<Option<(T, MessageInfo)>> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(m) = self.take_with_info()? {
                return Ok(Some(m));
            }
            let now = Instant::now();
            if now >= end || shutdown::shutdown_requested() {
                return Ok(None);
            }
            let slice = (end - now).min(Duration::from_millis(50));
            let got = smol::block_on(smol::future::or(
                async { Some(self.inner.async_take().await) },
                async {
                    smol::Timer::after(slice).await;
                    None
                },
            ));
            if let Some(r) = got {
                return r.map(Some).map_err(|e| RuntimeError::Read {
                    topic: self.topic.clone(),
                    message: e.to_string(),
                });
            }
        }
    }

    /// The async stream of messages (for nodes that run their own executor).
    pub fn raw(&self) -> &ros2_client::Subscription<T> {
        &self.inner
    }

    /// The resolved topic name.
    pub fn topic(&self) -> &str {
        &self.topic
    }
}
