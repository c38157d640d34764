//! ros2-client wrapper: nodes, --ros-args, parameters, QoS presets, TF, services, actions, netns guard.
