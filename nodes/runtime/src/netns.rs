//! Network safety: refuse to start DDS unless loopback is the only interface.
//!
//! `/proc/net/dev` is per network namespace, so a process inside `unshare -n` sees only `lo`.
//! Every constructor that creates a DDS participant calls [`netns_guard`] first. A deployed
//! robot, where DDS must reach the real network, opts out explicitly with
//! `BIMSCAN_ALLOW_HOST_NETWORK=1`; tests never set it.

use crate::error::{Result, RuntimeError};

/// Environment variable that allows DDS on a host with real interfaces (deployments only).
pub const ALLOW_HOST_NETWORK_ENV: &str = "BIMSCAN_ALLOW_HOST_NETWORK";

/// Interface names listed in a `/proc/net/dev` text.
pub fn interfaces_in_proc_net_dev(text: &str) -> Vec<String> {
    text.lines()
        .skip(2)
        .filter_map(|l| l.split_once(':').map(|(name, _)| name.trim().to_string()))
        .filter(|n| !n.is_empty())
        .collect()
}

/// The interfaces of this process's network namespace.
pub fn visible_interfaces() -> Result<Vec<String>> {
    let text = std::fs::read_to_string("/proc/net/dev").map_err(RuntimeError::NetnsCheck)?;
    Ok(interfaces_in_proc_net_dev(&text))
}

/// True when `lo` is the only network interface this process can see.
pub fn in_private_netns() -> Result<bool> {
    Ok(visible_interfaces()? == ["lo"])
}

/// The guard's decision for the interfaces `ifs`: only `lo` passes, unless the deployment
/// opted into the host network (`allow_host`, never in tests).
pub fn guard_decision(ifs: Vec<String>, allow_host: bool) -> Result<()> {
    if ifs == ["lo"] {
        return Ok(());
    }
    if allow_host {
        tracing::warn!("{ALLOW_HOST_NETWORK_ENV}=1: DDS may use interfaces {ifs:?}");
        return Ok(());
    }
    Err(RuntimeError::NotInPrivateNetns { interfaces: ifs })
}

/// Fails unless this process is in a loopback-only network namespace, or the deployment
/// opted into the host network with `BIMSCAN_ALLOW_HOST_NETWORK=1`.
pub fn netns_guard() -> Result<()> {
    let allow = std::env::var(ALLOW_HOST_NETWORK_ENV).as_deref() == Ok("1");
    guard_decision(visible_interfaces()?, allow)
}

/// The guard for tests: never honours `BIMSCAN_ALLOW_HOST_NETWORK`, so a DDS test run outside
/// a private namespace FAILS with a clear message instead of touching the real network.
pub fn netns_guard_strict() -> Result<()> {
    guard_decision(visible_interfaces()?, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_proc_net_dev() {
        let text = "Inter-|   Receive                            |  Transmit\n \
                    face |bytes    packets errs drop fifo frame|bytes\n    \
                    lo:       0       0    0    0    0     0 0\n  \
                    eth0: 1234 5 0 0 0 0 0\n";
        assert_eq!(interfaces_in_proc_net_dev(text), ["lo", "eth0"]);
    }

    #[test]
    fn loopback_only_is_recognised() {
        let text = "h1\nh2\n    lo: 0 0 0\n";
        assert_eq!(interfaces_in_proc_net_dev(text), ["lo"]);
    }

    #[test]
    fn only_loopback_passes_unless_the_deployment_opts_in() {
        let ifs = |names: &[&str]| names.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert!(guard_decision(ifs(&["lo"]), false).is_ok());
        for seen in [&["lo", "eth0"][..], &["eth0"], &[], &["lo", "lo"]] {
            match guard_decision(ifs(seen), false) {
                Err(RuntimeError::NotInPrivateNetns { interfaces }) => {
                    assert_eq!(interfaces, ifs(seen))
                }
                other => panic!("{seen:?}: {other:?}"),
            }
        }
        assert!(guard_decision(ifs(&["lo", "eth0"]), true).is_ok());
        let e = guard_decision(ifs(&["lo", "wlan0"]), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("wlan0") && e.contains("refusing"), "{e}");
    }
}
