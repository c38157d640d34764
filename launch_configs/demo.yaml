# The runtime's demo graph: a talker (latched /map, /tf_static, /tf, chatter, scan, tiles,
# get_map service, scan_station action) and a listener that checks everything and exits.
# The listener is required: when it is done the launcher stops the talker and exits.
#   bimscan launch launch_configs/demo.yaml
launch:
  - node:
      exec: runtime_demo
      args: talker
      name: talker
      namespace: /demo
      param:
        - from: launch_configs/params/demo.yaml
        - {name: count, value: 1000}
      respawn: true
      respawn_delay: 1.0
  - node:
      exec: runtime_demo
      args: listener
      name: listener
      namespace: /demo
      param:
        - from: launch_configs/params/demo.yaml
        - {name: expect, value: 3}
      remap:
        # absolute names are not namespaced: the remap below is a no-op kept as an example
        - {from: /map, to: /map}
      required: true
