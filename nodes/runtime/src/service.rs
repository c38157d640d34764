//! Service servers (a handler on its own thread) and clients (calls with timeout and retry).
//!
//! The [`ros2_client::ServiceMapping`] is the node's deployment setting
//! ([`crate::DdsSettings::service_mapping`]): `Enhanced` talks to rmw_fastrtps peers,
//! `Cyclone` to rmw_cyclonedds peers. A wrong mapping does not fail loudly (the peer decodes
//! garbage), so it must follow the peers' `RMW_IMPLEMENTATION`.

use crate::panic_guard::{error_reply, run_guarded};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use bimscan_msgs::RosMessage;
use serde::{de::DeserializeOwned, Serialize};

use crate::error::{Result, RuntimeError};
use crate::node::Node;
use crate::shutdown;
use crate::wire::{service_type_name, Wire};
use crate::Qos;

fn parse_srv_type(type_name: &str) -> Result<ros2_client::ServiceTypeName> {
    match type_name.split('/').collect::<Vec<_>>().as_slice() {
        [pkg, "srv", name] if !pkg.is_empty() && !name.is_empty() => {
            Ok(ros2_client::ServiceTypeName::new(pkg, name))
        }
        _ => Err(RuntimeError::TypeName {
            type_name: type_name.into(),
            message: "expected `package/srv/Name`".into(),
        }),
    }
}

/// A service client. Each call waits up to a timeout and re-sends the request up to `retries`
/// times: the first request after discovery can be lost when the server has not yet matched
/// our writer (see `../shared/reference/dds.md` §4), and ros2-client's own call never times out.
/// Re-sent requests may run twice on the server, so services should be idempotent.
pub struct ServiceClient<Req, Resp>
where
    Req: Serialize + DeserializeOwned + Clone + 'static,
    Resp: Serialize + DeserializeOwned + 'static,
{
    inner: ros2_client::Client<Wire<Req>, Wire<Resp>>,
    name: String,
}

/// Largest service reply, in serialized bytes, that RustDDS 0.15.1 puts on the wire intact.
///
/// A larger reply is sent as DATA_FRAG submessages carrying the reply's inline QoS, and those
/// datagrams are malformed (Cyclone DDS drops them as "malformed packet"; RustDDS's own debug
/// assertion on the message size fires, see the workspace Cargo.toml). Measured here with a
/// 90 kB nav_msgs/GetMap reply; topics of any size are not affected. Servers whose replies
/// can be large must answer with a smaller reply and point to a topic instead.
pub const MAX_SERVICE_REPLY_BYTES: usize = 60_000;

impl<Req, Resp> ServiceClient<Req, Resp>
where
    Req: Serialize + DeserializeOwned + Clone + 'static,
    Resp: Serialize + DeserializeOwned + 'static,
{
    /// Calls the service: `timeout` per attempt, `retries` extra attempts.
    pub fn call(&self, request: Req, timeout: Duration, retries: u32) -> Result<Resp> {
        let started = Instant::now();
        for attempt in 0..=retries {
            if shutdown::shutdown_requested() {
                return Err(RuntimeError::Shutdown);
            }
            let id = self
                .inner
                .send_request(Wire(request.clone()))
                .map_err(|e| RuntimeError::Service {
                    what: self.name.clone(),
                    message: format!("sending request: {e}"),
                })?;
            let got = smol::block_on(smol::future::or(
                async { Some(self.inner.async_receive_response(id).await) },
                async {
                    smol::Timer::after(timeout).await;
                    None
                },
            ));
            match got {
                Some(Ok(Wire(resp))) => return Ok(resp),
                Some(Err(e)) => {
                    return Err(RuntimeError::Service {
                        what: self.name.clone(),
                        message: format!(
                            "bad reply ({e}); does the server use the same service mapping?"
                        ),
                    })
                }
                None => tracing::warn!(
                    "{}: no reply within {:.1} s (attempt {}/{})",
                    self.name,
                    timeout.as_secs_f64(),
                    attempt + 1,
                    retries + 1
                ),
            }
        }
        Err(RuntimeError::Timeout {
            what: format!("service call {}", self.name),
            seconds: started.elapsed().as_secs_f64(),
        })
    }

    /// The resolved service name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl Node {
    /// Serves `name` with `handler` on a background thread until the node is dropped or
    /// shutdown is requested. The service type comes from `Req::DDS_TYPE_NAME`
    /// (`pkg::srv::dds_::X_Request_` serves `pkg/srv/X`).
    pub fn create_service<Req, Resp, F>(&self, name: &str, handler: F) -> Result<()>
    where
        Req: RosMessage + Clone + Send + 'static,
        Resp: RosMessage + Default + Send + 'static,
        F: FnMut(Req) -> Resp + Send + 'static,
    {
        let stype = service_type_name(Req::DDS_TYPE_NAME)?;
        self.create_service_with_type(name, stype, handler)
    }

    /// Like [`Node::create_service`] with an explicit type `pkg/srv/Name`.
    pub fn create_service_typed<Req, Resp, F>(
        &self,
        name: &str,
        type_name: &str,
        handler: F,
    ) -> Result<()>
    where
        Req: Serialize + DeserializeOwned + Clone + Send + 'static,
        Resp: Serialize + DeserializeOwned + Default + Send + 'static,
        F: FnMut(Req) -> Resp + Send + 'static,
    {
        self.create_service_with_type(name, parse_srv_type(type_name)?, handler)
    }

    fn create_service_with_type<Req, Resp, F>(
        &self,
        name: &str,
        stype: ros2_client::ServiceTypeName,
        mut handler: F,
    ) -> Result<()>
    where
        Req: Serialize + DeserializeOwned + Clone + Send + 'static,
        Resp: Serialize + DeserializeOwned + Default + Send + 'static,
        F: FnMut(Req) -> Resp + Send + 'static,
    {
        let (full, rname) = self.ros_name(name)?;
        let mapping = self.service_mapping();
        let server = self
            .with_raw(|raw| {
                raw.create_server::<Wire<Req>, Wire<Resp>>(
                    mapping,
                    &rname,
                    &stype,
                    Qos::SERVICES,
                    Qos::SERVICES,
                )
            })
            .map_err(|e| RuntimeError::create(format!("service {full}"), e))?;
        let stop = self.stop_flag();
        let thread_name = full.clone();
        let t = std::thread::Builder::new()
            .name(format!("srv {full}"))
            .spawn(move || {
                while !stop.load(Ordering::SeqCst) && !shutdown::shutdown_requested() {
                    let got = smol::block_on(smol::future::or(
                        async { Some(server.async_receive_request().await) },
                        async {
                            smol::Timer::after(Duration::from_millis(100)).await;
                            None
                        },
                    ));
                    match got {
                        None => {}
                        Some(Err(e)) => tracing::warn!(
                            "{thread_name}: undecodable request ({e}); is the client using the \
                             {mapping:?} service mapping?"
                        ),
                        Some(Ok((id, Wire(req)))) => {
                            let resp = match run_guarded(|| handler(req)) {
                                Ok(resp) => resp,
                                Err(e) => {
                                    tracing::error!(
                                        "{thread_name}: the handler panicked ({e}); \
                                         replying with an error and serving on"
                                    );
                                    error_reply(&e)
                                }
                            };
                            if let Err(e) = server.send_response(id, Wire(resp)) {
                                tracing::warn!("{thread_name}: cannot send reply: {e}");
                            }
                        }
                    }
                }
            })
            .map_err(|e| RuntimeError::create("service thread", e))?;
        self.register_thread(t);
        Ok(())
    }

    /// A client of service `name`; the type comes from `Req::DDS_TYPE_NAME`.
    pub fn create_client<Req, Resp>(&self, name: &str) -> Result<ServiceClient<Req, Resp>>
    where
        Req: RosMessage + Clone + 'static,
        Resp: RosMessage + 'static,
    {
        let stype = service_type_name(Req::DDS_TYPE_NAME)?;
        self.create_client_with_type(name, stype)
    }

    /// Like [`Node::create_client`] with an explicit type `pkg/srv/Name`.
    pub fn create_client_typed<Req, Resp>(
        &self,
        name: &str,
        type_name: &str,
    ) -> Result<ServiceClient<Req, Resp>>
    where
        Req: Serialize + DeserializeOwned + Clone + 'static,
        Resp: Serialize + DeserializeOwned + 'static,
    {
        self.create_client_with_type(name, parse_srv_type(type_name)?)
    }

    fn create_client_with_type<Req, Resp>(
        &self,
        name: &str,
        stype: ros2_client::ServiceTypeName,
    ) -> Result<ServiceClient<Req, Resp>>
    where
        Req: Serialize + DeserializeOwned + Clone + 'static,
        Resp: Serialize + DeserializeOwned + 'static,
    {
        let (full, rname) = self.ros_name(name)?;
        let mapping = self.service_mapping();
        let inner = self
            .with_raw(|raw| {
                raw.create_client::<Wire<Req>, Wire<Resp>>(
                    mapping,
                    &rname,
                    &stype,
                    Qos::SERVICES,
                    Qos::SERVICES,
                )
            })
            .map_err(|e| RuntimeError::create(format!("client {full}"), e))?;
        Ok(ServiceClient { inner, name: full })
    }

    /// Waits until the client's request and reply topics are matched, then `settle` longer so
    /// the server's side has matched too; false on timeout.
    pub fn wait_for_service<Req, Resp>(
        &self,
        client: &ServiceClient<Req, Resp>,
        timeout: Duration,
        settle: Duration,
    ) -> bool
    where
        Req: Serialize + DeserializeOwned + Clone + 'static,
        Resp: Serialize + DeserializeOwned + 'static,
    {
        let found = self.with_raw(|raw| {
            smol::block_on(smol::future::or(
                async {
                    client.inner.wait_for_service(raw).await;
                    true
                },
                async {
                    smol::Timer::after(timeout).await;
                    false
                },
            ))
        });
        found && shutdown::sleep_unless_shutdown(settle)
    }
}
