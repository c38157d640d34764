//! Logging to stdout and `/rosout` (rcl_interfaces/Log) through `tracing`.
//!
//! Nodes log with the ordinary `tracing::info!`/`warn!`/... macros. [`init`] installs a
//! subscriber that prints to stdout and, once a node exists, publishes each event of the
//! node's own crates as an `rcl_interfaces/msg/Log` on `/rosout`. Events of the DDS stack
//! (`rustdds`, `ros2_client`) are printed but never published, which also prevents a feedback
//! loop through the rosout writer.

use std::cell::Cell;
use std::sync::{Arc, Mutex, OnceLock};

use ros2_client::builtin_interfaces::Time;
use ros2_client::{Log, Publisher};
use tracing::field::{Field, Visit};
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::layer::{Context, SubscriberExt};
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::{EnvFilter, Layer};

struct RosoutSink {
    writer: Publisher<Log>,
    logger_name: String,
}

static SINK: OnceLock<Mutex<Option<Arc<RosoutSink>>>> = OnceLock::new();

thread_local! {
    static IN_ROSOUT: Cell<bool> = const { Cell::new(false) };
}

fn sink_slot() -> &'static Mutex<Option<Arc<RosoutSink>>> {
    SINK.get_or_init(|| Mutex::new(None))
}

/// Routes events to `/rosout` through `writer` as logger `logger_name` (the node's name with
/// dots, like rcl: `robot.map_builder`). The first node of a process keeps the sink.
pub(crate) fn attach_rosout(writer: Publisher<Log>, logger_name: String) {
    let mut slot = sink_slot().lock().unwrap_or_else(|e| e.into_inner());
    if slot.is_none() {
        *slot = Some(Arc::new(RosoutSink {
            writer,
            logger_name,
        }));
    }
}

/// Stops publishing to `/rosout` (when the node that owns the sink goes away).
pub(crate) fn detach_rosout() {
    *sink_slot().lock().unwrap_or_else(|e| e.into_inner()) = None;
}

#[derive(Default)]
struct MessageVisitor {
    message: String,
    fields: String,
}

impl Visit for MessageVisitor {
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.message = format!("{value:?}");
        } else {
            self.fields
                .push_str(&format!(" {}={value:?}", field.name()));
        }
    }
    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.message = value.to_string();
        } else {
            self.fields.push_str(&format!(" {}={value}", field.name()));
        }
    }
}

struct RosoutLayer;

impl<S: Subscriber> Layer<S> for RosoutLayer {
    fn on_event(&self, event: &Event<'_>, _ctx: Context<'_, S>) {
        let meta = event.metadata();
        let target = meta.target();
        if target.starts_with("rustdds")
            || target.starts_with("ros2_client")
            || target.starts_with("mio")
        {
            return;
        }
        if IN_ROSOUT.with(|f| f.replace(true)) {
            return;
        }
        let sink = sink_slot().lock().ok().and_then(|s| s.clone());
        if let Some(sink) = sink {
            let mut v = MessageVisitor::default();
            event.record(&mut v);
            let level = match *meta.level() {
                Level::ERROR => Log::ERROR,
                Level::WARN => Log::WARN,
                Level::INFO => Log::INFO,
                _ => Log::DEBUG,
            };
            let _ = sink.writer.publish(Log {
                stamp: Time::now(),
                level,
                name: sink.logger_name.clone(),
                msg: format!("{}{}", v.message, v.fields),
                file: meta.file().unwrap_or("").to_string(),
                function: target.to_string(),
                line: meta.line().unwrap_or(0),
            });
        }
        IN_ROSOUT.with(|f| f.set(false));
    }
}

/// Installs the stdout + `/rosout` subscriber once per process. `level` is the default level
/// (`--log-level`, else `RUST_LOG`, else `info`); the DDS stack only its errors (its warnings are mostly per-packet noise).
pub fn init(level: Option<&str>, stdout: bool) {
    let spec = match (level, std::env::var("RUST_LOG")) {
        (Some(l), _) => format!("{},rustdds=error,ros2_client=error", l.to_lowercase()),
        (None, Ok(env)) if !env.is_empty() => env,
        _ => "info,rustdds=error,ros2_client=error".to_string(),
    };
    let filter = EnvFilter::try_new(&spec).unwrap_or_else(|_| EnvFilter::new("info"));
    let fmt = stdout.then(|| {
        tracing_subscriber::fmt::layer()
            .with_writer(std::io::stdout)
            .with_target(false)
    });
    let _ = tracing_subscriber::registry()
        .with(filter)
        .with(fmt)
        .with(RosoutLayer)
        .try_init();
}
