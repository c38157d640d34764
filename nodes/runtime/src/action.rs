//! Action servers (one goal at a time, a blocking handler with a feedback callback) and
//! clients (send, follow feedback, get the result, with a timeout).

use crate::panic_guard::{error_reply, run_guarded};
use std::sync::atomic::Ordering;
use std::time::Duration;

use bimscan_msgs::RosMessage;
use futures::{FutureExt, StreamExt};
use ros2_client::action::{
    ActionClientQosPolicies, ActionServerQosPolicies, GoalEndStatus, GoalStatusEnum,
};
use ros2_client::AsyncActionServer;
use serde::{de::DeserializeOwned, Serialize};

use crate::error::{Result, RuntimeError};
use crate::node::Node;
use crate::shutdown;
use crate::wire::{action_type_name, Wire};
use crate::Qos;

fn server_qos() -> ActionServerQosPolicies {
    ActionServerQosPolicies {
        goal_service: Qos::SERVICES,
        result_service: Qos::SERVICES,
        cancel_service: Qos::SERVICES,
        feedback_publisher: Qos::DEFAULT,
        // The status topic must be transient local (ROS 2 action design).
        status_publisher: Qos::LATCHED,
    }
}

fn client_qos() -> ActionClientQosPolicies {
    ActionClientQosPolicies {
        goal_service: Qos::SERVICES,
        result_service: Qos::SERVICES,
        cancel_service: Qos::SERVICES,
        feedback_subscription: Qos::DEFAULT,
        status_subscription: Qos::LATCHED,
    }
}

/// What an action handler returns: the result and whether it succeeded.
pub enum GoalOutcome<R> {
    /// The goal was reached.
    Succeeded(R),
    /// The goal failed; the result says how far it got.
    Aborted(R),
}

/// Final state of a goal as the client sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalStatus {
    /// Reached.
    Succeeded,
    /// Aborted by the server.
    Aborted,
    /// Canceled.
    Canceled,
    /// Any other final status the server reported.
    Other(i8),
}

impl From<GoalStatusEnum> for GoalStatus {
    fn from(s: GoalStatusEnum) -> Self {
        match s {
            GoalStatusEnum::Succeeded => GoalStatus::Succeeded,
            GoalStatusEnum::Aborted => GoalStatus::Aborted,
            GoalStatusEnum::Canceled => GoalStatus::Canceled,
            other => GoalStatus::Other(other as i8),
        }
    }
}

/// An action client.
pub struct ActionClient<G, R, F>
where
    G: Serialize + DeserializeOwned + Clone + 'static,
    R: Serialize + DeserializeOwned + Clone + 'static,
    F: Serialize + DeserializeOwned + 'static,
{
    inner: ros2_client::ActionClient<Wire<G>, Wire<R>, Wire<F>>,
    name: String,
}

impl<G, R, F> ActionClient<G, R, F>
where
    G: Serialize + DeserializeOwned + Clone + 'static,
    R: Serialize + DeserializeOwned + Clone + 'static,
    F: Serialize + DeserializeOwned + 'static,
{
    /// Sends `goal`, calls `on_feedback` for each feedback, returns the final status and
    /// result; fails if the goal is rejected or nothing completes within `timeout`.
    pub fn run(
        &self,
        goal: G,
        timeout: Duration,
        mut on_feedback: impl FnMut(F),
    ) -> Result<(GoalStatus, R)> {
        let work = async {
            let (goal_id, resp) = self.inner.async_send_goal(Wire(goal)).await.map_err(|e| {
                RuntimeError::Service {
                    what: self.name.clone(),
                    message: format!("send goal: {e:?}"),
                }
            })?;
            if !resp.accepted {
                return Err(RuntimeError::Service {
                    what: self.name.clone(),
                    message: "goal rejected".into(),
                });
            }
            let feedback = self.inner.feedback_stream(goal_id);
            futures::pin_mut!(feedback);
            let result = self.inner.async_request_result(goal_id).fuse();
            futures::pin_mut!(result);
            loop {
                futures::select! {
                    fb = feedback.select_next_some() => {
                        if let Ok(Wire(f)) = fb { on_feedback(f) }
                    }
                    r = result => {
                        let (status, Wire(res)) = r.map_err(|e| RuntimeError::Service {
                            what: self.name.clone(),
                            message: format!("get result: {e:?}"),
                        })?;
                        // Feedback published just before the result may still be queued.
                        while let Ok(Some(Wire(f))) = self.inner.receive_feedback(goal_id) {
                            on_feedback(f);
                        }
                        return Ok((GoalStatus::from(status), res));
                    }
                }
            }
        };
        smol::block_on(smol::future::or(work, async {
            smol::Timer::after(timeout).await;
            Err(RuntimeError::Timeout {
                what: format!("action {}", self.name),
                seconds: timeout.as_secs_f64(),
            })
        }))
    }

    /// The resolved action name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// Lets an action handler publish feedback.
pub struct FeedbackSink<'a, G, R, F>
where
    G: Serialize + DeserializeOwned + Clone + 'static,
    R: Serialize + DeserializeOwned + Clone + 'static,
    F: Serialize + DeserializeOwned + 'static,
{
    server: &'a AsyncActionServer<Wire<G>, Wire<R>, Wire<F>>,
    handle: ros2_client::action::ExecutingGoalHandle<Wire<G>>,
}

impl<G, R, F> FeedbackSink<'_, G, R, F>
where
    G: Serialize + DeserializeOwned + Clone + 'static,
    R: Serialize + DeserializeOwned + Clone + 'static,
    F: Serialize + DeserializeOwned + 'static,
{
    /// Publishes one feedback message.
    pub fn publish(&self, feedback: F) {
        if let Err(e) = smol::block_on(
            self.server
                .publish_feedback(self.handle.clone(), Wire(feedback)),
        ) {
            let _ = e;
            tracing::warn!("cannot publish action feedback (goal no longer executing)");
        }
    }
}

impl Node {
    /// Serves action `name` on a background thread: each goal is accepted and `handler` runs
    /// it to completion (one goal at a time). Types come from `G::DDS_TYPE_NAME`
    /// (`pkg::action::dds_::X_Goal_` serves `pkg/action/X`).
    pub fn create_action_server<G, R, F, H>(&self, name: &str, mut handler: H) -> Result<()>
    where
        G: RosMessage + Clone + Send + 'static,
        R: RosMessage + Clone + Default + Send + 'static,
        F: RosMessage + Send + 'static,
        H: FnMut(G, &FeedbackSink<'_, G, R, F>) -> GoalOutcome<R> + Send + 'static,
    {
        let atype = action_type_name(G::DDS_TYPE_NAME)?;
        let (full, rname) = self.ros_name(name)?;
        let mapping = self.service_mapping();
        let server = self
            .with_raw(|raw| {
                raw.create_action_server::<Wire<G>, Wire<R>, Wire<F>>(
                    mapping,
                    &rname,
                    &atype,
                    server_qos(),
                )
            })
            .map_err(|e| RuntimeError::create(format!("action server {full}"), e))?;
        let server = AsyncActionServer::new(server);
        let stop = self.stop_flag();
        let t = std::thread::Builder::new()
            .name(format!("action {full}"))
            .spawn(move || {
                while !stop.load(Ordering::SeqCst) && !shutdown::shutdown_requested() {
                    let new = smol::block_on(smol::future::or(
                        async { Some(server.receive_new_goal().await) },
                        async {
                            smol::Timer::after(Duration::from_millis(100)).await;
                            None
                        },
                    ));
                    let Some(Ok(handle)) = new else { continue };
                    let Some(Wire(goal)) = server.get_new_goal(handle.clone()) else {
                        continue;
                    };
                    let run = async {
                        let accepted = server
                            .accept_goal(handle)
                            .await
                            .map_err(|e| format!("{e:?}"))?;
                        let exec = server
                            .start_executing_goal(accepted)
                            .await
                            .map_err(|e| format!("{e:?}"))?;
                        Ok::<_, String>(exec)
                    };
                    let exec = match smol::block_on(run) {
                        Ok(e) => e,
                        Err(e) => {
                            tracing::warn!("{full}: cannot start goal: {e}");
                            continue;
                        }
                    };
                    let sink = FeedbackSink {
                        server: &server,
                        handle: exec.clone(),
                    };
                    let (status, result) = match run_guarded(|| handler(goal, &sink)) {
                        Ok(GoalOutcome::Succeeded(r)) => (GoalEndStatus::Succeeded, r),
                        Ok(GoalOutcome::Aborted(r)) => (GoalEndStatus::Aborted, r),
                        Err(e) => {
                            tracing::error!(
                                "{full}: the goal handler panicked ({e}); goal aborted, \
                                 serving on"
                            );
                            (GoalEndStatus::Aborted, error_reply(&e))
                        }
                    };
                    // Resolves once the client asked for the result; bounded so a vanished
                    // client cannot block the server forever.
                    let sent = smol::block_on(smol::future::or(
                        async {
                            Some(
                                server
                                    .send_result_response(exec, status, Wire(result))
                                    .await,
                            )
                        },
                        async {
                            smol::Timer::after(Duration::from_secs(30)).await;
                            None
                        },
                    ));
                    match sent {
                        Some(Ok(())) => {}
                        Some(Err(e)) => tracing::warn!("{full}: cannot send result: {e:?}"),
                        None => {
                            tracing::warn!("{full}: no client asked for the result within 30 s")
                        }
                    }
                }
            })
            .map_err(|e| RuntimeError::create("action thread", e))?;
        self.register_thread(t);
        Ok(())
    }

    /// Waits until the action's goal service is matched, then `settle` longer so the
    /// server's result and feedback sides have matched too; false on timeout.
    pub fn wait_for_action_server<G, R, F>(
        &self,
        client: &ActionClient<G, R, F>,
        timeout: Duration,
        settle: Duration,
    ) -> bool
    where
        G: Serialize + DeserializeOwned + Clone + 'static,
        R: Serialize + DeserializeOwned + Clone + 'static,
        F: Serialize + DeserializeOwned + 'static,
    {
        let found = self.with_raw(|raw| {
            smol::block_on(smol::future::or(
                async {
                    client.inner.goal_client().wait_for_service(raw).await;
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

    /// A client of action `name`.
    pub fn create_action_client<G, R, F>(&self, name: &str) -> Result<ActionClient<G, R, F>>
    where
        G: RosMessage + Clone + 'static,
        R: RosMessage + Clone + 'static,
        F: RosMessage + 'static,
    {
        let atype = action_type_name(G::DDS_TYPE_NAME)?;
        let (full, rname) = self.ros_name(name)?;
        let mapping = self.service_mapping();
        let inner = self
            .with_raw(|raw| {
                raw.create_action_client::<Wire<G>, Wire<R>, Wire<F>>(
                    mapping,
                    &rname,
                    &atype,
                    client_qos(),
                )
            })
            .map_err(|e| RuntimeError::create(format!("action client {full}"), e))?;
        Ok(ActionClient { inner, name: full })
    }
}
