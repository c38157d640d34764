//! `bimscan bag record` and `bimscan bag play`: bags over DDS.
//!
//! Record discovers topics and their types through the ROS graph (DDS discovery), subscribes
//! each with a QoS compatible with what its publishers offer (so latched topics are caught
//! even when published long before) and writes the raw CDR into a rosbag2-compatible MCAP
//! (bimscan-bag) with the publishers' `offered_qos_profiles`. New topics and publishers that
//! come and go are picked up while recording. Play republishes with the recorded QoS;
//! transient-local writers keep their last sample for late joiners (see `--linger`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context};
use bimscan_bag::qos as bagqos;
use bimscan_bag::{BagReader, BagWriter, MessageFilter, WriterOptions};
use bimscan_runtime::qos_types::{
    Durability, History, QosProfile as DdsQos, Reliability, WhenFull,
};
use bimscan_runtime::rawtopic::{graph_topics, RawReader, RawSample, RawWriter};
use bimscan_runtime::shutdown::{shutdown_requested, sleep_unless_shutdown};
use bimscan_runtime::{Node, NodeBuilder, Qos, RosArgs};

/// Arguments of `bimscan bag record`.
#[derive(Debug, clap::Args)]
pub struct RecordArgs {
    /// Record every topic of the graph.
    #[arg(short = 'a', long = "all")]
    pub all: bool,
    /// Topics to record (absolute names).
    pub topics: Vec<String>,
    /// Output .mcap file.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Stop after this many seconds (default: until Ctrl-C).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Also record /rosout and /parameter_events.
    #[arg(long)]
    pub include_hidden: bool,
}

/// Arguments of `bimscan bag play`.
#[derive(Debug, clap::Args)]
pub struct PlayArgs {
    /// The bag (.mcap file or rosbag2 folder).
    pub bag: PathBuf,
    /// Playback speed factor.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Publish /clock (rosgraph_msgs/Clock) with the bag's time.
    #[arg(long)]
    pub clock: bool,
    /// Play again from the start when done, until Ctrl-C.
    #[arg(long = "loop")]
    pub repeat: bool,
    /// Only these topics.
    #[arg(long, num_args = 1..)]
    pub topics: Vec<String>,
    /// Skip the first S seconds of the bag.
    #[arg(long, default_value_t = 0.0)]
    pub start_offset: f64,
    /// Wait up to S seconds for subscribers before starting (0: start at once).
    #[arg(long, default_value_t = 1.0)]
    pub wait_for_subscribers: f64,
    /// Stay up S seconds after the last message so late joiners still get latched topics.
    #[arg(long, default_value_t = 0.0)]
    pub linger: f64,
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

fn to_bag_qos(q: &DdsQos) -> bagqos::QosProfile {
    let mut p = bagqos::QosProfile::reliable(10);
    p.reliability = match q.reliability {
        Reliability::BestEffort => bagqos::Reliability::BestEffort,
        Reliability::Reliable { .. } => bagqos::Reliability::Reliable,
    };
    p.durability = match q.durability {
        Durability::Volatile => bagqos::Durability::Volatile,
        Durability::TransientLocal => bagqos::Durability::TransientLocal,
    };
    match q.history {
        History::KeepLast { depth } => {
            p.history = bagqos::History::KeepLast;
            p.depth = depth as u32;
        }
        History::KeepAll => {
            p.history = bagqos::History::KeepAll;
            p.depth = 0;
        }
    }
    p
}

/// The QoS to play a recorded topic with: reliable and transient local when any recorded
/// publisher was (a latched topic stays latched), the largest depth.
fn play_qos(profiles: &[bagqos::QosProfile]) -> DdsQos {
    let reliable = profiles.is_empty()
        || profiles
            .iter()
            .any(|p| p.reliability != bagqos::Reliability::BestEffort);
    let latched = profiles
        .iter()
        .any(|p| p.durability == bagqos::Durability::TransientLocal);
    let depth = profiles
        .iter()
        .map(|p| p.depth as usize)
        .max()
        .unwrap_or(10)
        .max(1);
    let base = if reliable { Qos::DEFAULT } else { Qos::SENSOR };
    let mut q = base;
    q.durability = if latched {
        Durability::TransientLocal
    } else {
        Durability::Volatile
    };
    q.history = History::KeepLast { depth };
    if reliable {
        q.reliability = Reliability::Reliable {
            when_full: WhenFull::Block,
        };
    }
    q
}

/// What a recorder subscription asks for: what the publishers offer (reliable only when all
/// offer it, transient local when any does), deep enough not to lose bursts.
fn record_qos(offered: &[DdsQos]) -> DdsQos {
    let all_reliable = offered
        .iter()
        .all(|q| matches!(q.reliability, Reliability::Reliable { .. }));
    let any_latched = offered
        .iter()
        .any(|q| q.durability == Durability::TransientLocal);
    let mut q = if all_reliable {
        Qos::DEFAULT
    } else {
        Qos::SENSOR
    };
    q.durability = if any_latched {
        Durability::TransientLocal
    } else {
        Durability::Volatile
    };
    q.history = History::KeepLast { depth: 1000 };
    q
}

fn make_node(name: &str) -> anyhow::Result<Node> {
    Ok(NodeBuilder::new(name)
        .args(RosArgs::default())
        .parameter_services(false)
        .build()?)
}

/// Runs `bimscan bag record`.
pub fn record(args: RecordArgs) -> anyhow::Result<()> {
    if !args.all && args.topics.is_empty() {
        bail!("give topics to record or -a for all");
    }
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be positive seconds, got {d}");
        }
    }
    let wanted: BTreeSet<String> = args.topics.iter().cloned().collect();
    let node = make_node("bimscan_bag_recorder")?;
    let mut writer = BagWriter::create(&args.output, WriterOptions::default())
        .with_context(|| format!("creating {}", args.output.display()))?;
    let mut readers: BTreeMap<String, RawReader> = BTreeMap::new();
    let mut skipped = BTreeSet::new();
    let started = Instant::now();
    let mut last_scan = Instant::now() - Duration::from_secs(1);
    let mut count = 0u64;
    tracing::info!("recording into {}", args.output.display());
    loop {
        if shutdown_requested()
            || args
                .duration
                .is_some_and(|d| started.elapsed().as_secs_f64() >= d)
        {
            break;
        }
        if last_scan.elapsed() >= Duration::from_millis(100) {
            last_scan = Instant::now();
            for t in graph_topics(&node) {
                if readers.contains_key(&t.name) || skipped.contains(&t.name) {
                    continue;
                }
                let hidden = t.name == "/rosout" || t.name == "/parameter_events";
                let take = if args.all {
                    !hidden || args.include_hidden
                } else {
                    wanted.contains(&t.name)
                };
                if !take {
                    continue;
                }
                if bimscan_msgs::type_info(&t.type_name).is_none() {
                    tracing::warn!(
                        "not recording {}: type {} unknown to bimscan-msgs",
                        t.name,
                        t.type_name
                    );
                    skipped.insert(t.name.clone());
                    continue;
                }
                let offered: Vec<bagqos::QosProfile> = t.offered.iter().map(to_bag_qos).collect();
                writer.add_topic(&t.name, &t.type_name, &bagqos::to_yaml(&offered))?;
                let reader =
                    RawReader::new(&node, &t.name, &t.dds_type_name, &record_qos(&t.offered))?;
                tracing::info!(
                    "recording {} [{}] ({} publisher(s))",
                    t.name,
                    t.type_name,
                    t.offered.len()
                );
                readers.insert(t.name.clone(), reader);
            }
        }
        let mut got = false;
        for (name, r) in readers.iter_mut() {
            while let Some((sample, source_ns)) = r.take()? {
                let recv = now_ns();
                writer.write(name, recv, source_ns.unwrap_or(recv), &sample.cdr)?;
                count += 1;
                got = true;
            }
        }
        if !got {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let summary = writer.finish()?;
    println!(
        "recorded {count} messages on {} topics into {}",
        summary.topic_counts.len(),
        summary.mcap_path.display()
    );
    for (t, n) in &summary.topic_counts {
        println!("  {t}: {n}");
    }
    Ok(())
}

/// Runs `bimscan bag play`.
pub fn play(args: PlayArgs) -> anyhow::Result<()> {
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= 1000.0) {
        bail!("--rate must be in (0, 1000], got {}", args.rate);
    }
    for (what, v) in [
        ("--start-offset", args.start_offset),
        ("--linger", args.linger),
        ("--wait-for-subscribers", args.wait_for_subscribers),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{what} must be non-negative seconds, got {v}");
        }
    }
    let reader =
        BagReader::open(&args.bag).with_context(|| format!("opening {}", args.bag.display()))?;
    let topics = reader.topics();
    let chosen: Vec<_> = topics
        .iter()
        .filter(|t| args.topics.is_empty() || args.topics.contains(&t.name))
        .collect();
    for want in &args.topics {
        if !topics.iter().any(|t| &t.name == want) {
            bail!(
                "topic {want} is not in the bag (it has {:?})",
                topics.iter().map(|t| &t.name).collect::<Vec<_>>()
            );
        }
    }
    let (start, _end) = reader.time_range().context("the bag has no messages")?;
    let node = make_node("bimscan_bag_player")?;
    let mut writers = BTreeMap::new();
    for t in &chosen {
        let profiles = bagqos::parse_yaml(&t.offered_qos_profiles).unwrap_or_default();
        let qos = play_qos(&profiles);
        let dds = t
            .type_name
            .split_once("/msg/")
            .map(|(pkg, name)| format!("{pkg}::msg::dds_::{name}_"))
            .with_context(|| {
                format!(
                    "topic {}: type {} is not a message type",
                    t.name, t.type_name
                )
            })?;
        writers.insert(t.name.clone(), RawWriter::new(&node, &t.name, &dds, &qos)?);
    }
    let clock = if args.clock {
        Some(node.create_publisher::<bimscan_msgs::rosgraph_msgs::Clock>("/clock", Qos::CLOCK)?)
    } else {
        None
    };
    if args.wait_for_subscribers > 0.0 {
        let end = Instant::now() + Duration::from_secs_f64(args.wait_for_subscribers);
        for w in writers.values() {
            let left = end.saturating_duration_since(Instant::now());
            w.wait_for_readers(&node, 1, left);
        }
    }
    let first = start + (args.start_offset * 1e9) as u64;
    let filter = MessageFilter {
        topics: Some(chosen.iter().map(|t| t.name.clone()).collect()),
        start: Some(first),
        end: None,
    };
    let mut total = 0u64;
    loop {
        let t0 = Instant::now();
        for m in reader.messages(filter.clone())? {
            let m = m?;
            let due =
                Duration::from_secs_f64(m.log_time.saturating_sub(first) as f64 * 1e-9 / args.rate);
            let wait = due.saturating_sub(t0.elapsed());
            if !wait.is_zero() && !sleep_unless_shutdown(wait) {
                break;
            }
            if shutdown_requested() {
                break;
            }
            if let Some(c) = &clock {
                let mut msg = bimscan_msgs::rosgraph_msgs::Clock::default();
                msg.clock.sec = (m.log_time / 1_000_000_000) as i32;
                msg.clock.nanosec = (m.log_time % 1_000_000_000) as u32;
                c.publish(msg)?;
            }
            if let Some(w) = writers.get(&m.topic.name) {
                w.write(RawSample { cdr: m.data })?;
                total += 1;
            }
        }
        if !args.repeat || shutdown_requested() {
            break;
        }
    }
    println!("played {total} messages from {}", args.bag.display());
    if args.linger > 0.0 {
        sleep_unless_shutdown(Duration::from_secs_f64(args.linger));
    }
    Ok(())
}
