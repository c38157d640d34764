# Parameters of the runtime demo nodes (ROS 2 parameter YAML).
/**:
  ros__parameters:
    use_sim_time: false
/demo/talker:
  ros__parameters:
    period_ms: 100
    linger_s: 0.0
    greeting: hello
/demo/listener:
  ros__parameters:
    timeout_s: 20.0
