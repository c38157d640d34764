//! In-process DDS tests of the runtime. They need a private loopback-only network namespace
//! (`tests/netns.sh cargo test ...`) and FAIL, never skip, outside one.

use std::process::Command;
use std::time::Duration;

use bimscan_msgs::nav_msgs::{GetMapRequest, GetMapResponse, OccupancyGrid};
use bimscan_msgs::std_msgs::String as RosString;
use bimscan_runtime::{
    reference, DdsSettings, DiscoveryRange, Node, NodeBuilder, Qos, ServiceMapping,
};

fn node(name: &str, domain: u16, mapping: ServiceMapping) -> Node {
    bimscan_runtime::netns_guard_strict().expect("DDS tests must run inside tests/netns.sh");
    NodeBuilder::new(name)
        .settings(DdsSettings {
            domain_id: domain,
            discovery: DiscoveryRange::Localhost,
            service_mapping: mapping,
            socket_buffer_bytes: 8 << 20,
        })
        .parameter_services(false)
        .build()
        .expect("node")
}

#[test]
fn guard_refuses_outside_a_private_namespace() {
    // Here, inside tests/netns.sh, the guard passes (outside it this test fails on purpose) ...
    bimscan_runtime::netns_guard_strict().expect("DDS tests must run inside tests/netns.sh");
    // ... and a node started where one more interface is visible is refused before it creates
    // a participant. The child runs in a namespace nested in this private one, beside a tap
    // device no process is attached to, so even a broken guard could reach no network.
    let out = Command::new("unshare")
        .args([
            "-n",
            "--",
            "sh",
            "-c",
            "ip tuntap add dev bimscan0 mode tap && exec \"$0\" params",
            env!("CARGO_BIN_EXE_runtime_demo"),
        ])
        .env_remove("BIMSCAN_ALLOW_HOST_NETWORK")
        .output()
        .expect("unshare runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!out.status.success(), "the node started: {text}");
    assert!(
        text.contains("refusing to start DDS") && text.contains("bimscan0"),
        "not refused by the guard: {text}"
    );
    assert!(
        !text.contains("node="),
        "the node got past the guard: {text}"
    );
}

#[test]
fn latched_topic_reaches_a_late_joiner() {
    let a = node("latch_pub", 61, ServiceMapping::Enhanced);
    let p = a
        .create_publisher::<OccupancyGrid>("/map", Qos::MAP)
        .unwrap();
    p.publish(reference::map()).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let b = node("latch_sub", 61, ServiceMapping::Enhanced);
    let s = b
        .create_subscription::<OccupancyGrid>("/map", Qos::MAP)
        .unwrap();
    let got = s.recv_timeout(Duration::from_secs(10)).unwrap();
    assert_eq!(got, Some(reference::map()));
}

#[test]
fn remapped_names_connect() {
    let a = node("remap_pub", 62, ServiceMapping::Enhanced);
    let b = node("remap_sub", 62, ServiceMapping::Enhanced);
    let p = a
        .create_publisher::<RosString>("/robot/chatter", Qos::DEFAULT)
        .unwrap();
    let s = b
        .create_subscription::<RosString>("/robot/chatter", Qos::DEFAULT)
        .unwrap();
    assert!(a.wait_for_subscribers(&p, 1, Duration::from_secs(10)));
    p.publish(RosString { data: "hi".into() }).unwrap();
    assert_eq!(
        s.recv_timeout(Duration::from_secs(10))
            .unwrap()
            .map(|m| m.data),
        Some("hi".into())
    );
}

fn service_round_trip(
    domain: u16,
    server_mapping: ServiceMapping,
    client_mapping: ServiceMapping,
) -> bool {
    let srv = node(&format!("srv{domain}"), domain, server_mapping);
    srv.create_service::<GetMapRequest, GetMapResponse, _>("get_map", |_| GetMapResponse {
        map: reference::map(),
    })
    .unwrap();
    let cli = node(&format!("cli{domain}"), domain, client_mapping);
    let c = cli
        .create_client::<GetMapRequest, GetMapResponse>("get_map")
        .unwrap();
    assert!(cli.wait_for_service(&c, Duration::from_secs(10), Duration::from_millis(200)));
    matches!(c.call(GetMapRequest::default(), Duration::from_secs(2), 2), Ok(r) if r.map == reference::map())
}

#[test]
fn service_enhanced_mapping() {
    assert!(service_round_trip(
        63,
        ServiceMapping::Enhanced,
        ServiceMapping::Enhanced
    ));
}

#[test]
fn service_cyclone_mapping() {
    assert!(service_round_trip(
        64,
        ServiceMapping::Cyclone,
        ServiceMapping::Cyclone
    ));
}

#[test]
fn mismatched_mapping_does_not_answer() {
    // A wrong mapping must not pass unnoticed: the client gets an error or a timeout.
    assert!(!service_round_trip(
        65,
        ServiceMapping::Cyclone,
        ServiceMapping::Enhanced
    ));
}

#[test]
fn a_panicking_service_handler_replies_with_an_error_and_keeps_serving() {
    use bimscan_msgs::std_srvs::{TriggerRequest, TriggerResponse};
    let srv = node("panicky", 71, ServiceMapping::Enhanced);
    let mut calls = 0u32;
    srv.create_service::<TriggerRequest, TriggerResponse, _>("trigger", move |_| {
        calls += 1;
        if calls == 1 {
            let empty: Vec<u8> = Vec::new();
            let _ = empty[calls as usize]; // an index out of bounds, as a hostile input gives
        }
        TriggerResponse {
            success: true,
            message: format!("call {calls}"),
        }
    })
    .unwrap();
    let cli = node("panicky_cli", 71, ServiceMapping::Enhanced);
    let c = cli
        .create_client::<TriggerRequest, TriggerResponse>("trigger")
        .unwrap();
    assert!(cli.wait_for_service(&c, Duration::from_secs(10), Duration::from_millis(200)));
    let first = c
        .call(TriggerRequest::default(), Duration::from_secs(3), 0)
        .expect("the panicking call is answered");
    assert!(!first.success);
    assert!(
        first.message.contains("panicked") && first.message.contains("index out of bounds"),
        "{}",
        first.message
    );
    let second = c
        .call(TriggerRequest::default(), Duration::from_secs(3), 1)
        .expect("the service still serves after a panic");
    assert!(second.success, "{second:?}");
    assert_eq!(second.message, "call 2");
}
