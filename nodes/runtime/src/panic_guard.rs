//! A panicking service or action handler must not take its server thread down with it (the
//! node would stay up looking healthy while the service is dead): the panic is caught, logged,
//! and answered with an error reply.

use std::panic::{catch_unwind, AssertUnwindSafe};

use serde::{de::DeserializeOwned, Serialize};
use serde_yaml::Value;

/// Runs `f`; on a panic returns the panic's message instead.
pub fn run_guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    // AssertUnwindSafe: after a panic the handler's own state may be half-updated; the server
    // keeps calling it, as rclcpp keeps a callback after an exception, and says so in the log.
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "non-text panic payload".to_string())
    })
}

/// The reply to a request whose handler panicked: the type's default with, where the type has
/// them, `success = false` and the error text in `message` / `error_msg` / `error` (ROS
/// services have no error channel; these are the fields bimscan's and ROS's types carry).
pub fn error_reply<R: Default + Serialize + DeserializeOwned>(error: &str) -> R {
    let text = format!("internal error: the handler panicked: {error}");
    let fallback = R::default();
    let Ok(Value::Mapping(mut m)) = serde_yaml::to_value(&fallback) else {
        return fallback;
    };
    if let Some(v @ Value::Bool(_)) = m.get_mut("success") {
        *v = Value::Bool(false);
    }
    for key in ["message", "error_msg", "error"] {
        if let Some(v @ Value::String(_)) = m.get_mut(key) {
            *v = Value::String(text.clone());
        }
    }
    serde_yaml::from_value(Value::Mapping(m)).unwrap_or(fallback)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_msgs::nav_msgs::GetMapResponse;
    use bimscan_msgs::std_srvs::TriggerResponse;

    #[test]
    fn a_panic_becomes_its_message() {
        assert_eq!(run_guarded(|| 3), Ok(3));
        assert_eq!(
            run_guarded(|| -> u8 { panic!("boom {}", 7) }),
            Err("boom 7".into())
        );
        assert_eq!(
            run_guarded(|| -> u8 { panic!("static") }),
            Err("static".into())
        );
    }

    #[test]
    fn error_replies_say_so_where_the_type_can() {
        let r: TriggerResponse = error_reply("index out of bounds");
        assert!(!r.success);
        assert!(
            r.message.contains("panicked: index out of bounds"),
            "{}",
            r.message
        );
        // A type without such fields still gets an answer (its default), not silence.
        let m: GetMapResponse = error_reply("x");
        assert_eq!(m, GetMapResponse::default());
    }
}
