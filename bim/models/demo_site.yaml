# bimscan's bundled default site: one storey of a small office under fit-out.
# Four rooms off a corridor, five doors, two columns,
# and a DN100/DN50 pipe run under the ceiling of the east room with a 90-degree elbow.
# `asbuilt_offset`/`asbuilt_lean` (metres) describe how the real building departs from the
# design; only the simulated scanner sees them (bimscan demo), the design IFC ignores them.
name: bimscan_demo_site
storey: Level 0
height: 2.8
slab_thickness: 0.25
outline: [[-0.125, -0.125], [16.125, -0.125], [16.125, 10.125], [-0.125, 10.125]]
walls:
  - { a: [0.0, 0.0], b: [16.0, 0.0], thickness: 0.25 }                          # 0 south facade
  - { a: [16.0, 0.0], b: [16.0, 10.0], thickness: 0.25, asbuilt_offset: 0.012 }  # 1 east facade
  - { a: [16.0, 10.0], b: [0.0, 10.0], thickness: 0.25 }                        # 2 north facade
  - { a: [0.0, 10.0], b: [0.0, 0.0], thickness: 0.25 }                          # 3 west facade
  - { a: [0.0, 4.0], b: [16.0, 4.0], thickness: 0.15, asbuilt_offset: -0.018 }  # 4 corridor south
  - { a: [0.0, 6.0], b: [16.0, 6.0], thickness: 0.15 }                          # 5 corridor north
  - { a: [6.0, 0.0], b: [6.0, 4.0], thickness: 0.12, asbuilt_lean: 0.008 }      # 6 room A | room B
  - { a: [9.0, 6.0], b: [9.0, 10.0], thickness: 0.12 }                          # 7 room C | room D
doors:
  - { wall: 4, offset: 2.5, width: 0.9, height: 2.1 }    # corridor -> room A
  - { wall: 4, offset: 10.5, width: 1.0, height: 2.1 }   # corridor -> room B
  - { wall: 5, offset: 4.0, width: 0.9, height: 2.1 }    # corridor -> room C
  - { wall: 5, offset: 12.0, width: 0.9, height: 2.1 }   # corridor -> room D
  - { wall: 3, offset: 4.3, width: 1.2, height: 2.2 }    # west entrance into the corridor
columns:
  - { center: [9.5, 2.0], size: [0.4, 0.4] }
  - { center: [13.0, 2.0], size: [0.4, 0.4] }
pipes:
  - { start: [6.6, 1.0, 2.45], end: [14.63, 1.0, 2.45], outer_radius: 0.05715, wall_thickness: 0.006 }
  - { start: [14.8, 1.17, 2.45], end: [14.8, 3.6, 2.45], outer_radius: 0.05715, wall_thickness: 0.006 }
  - { start: [6.6, 1.4, 2.35], end: [15.2, 1.4, 2.35], outer_radius: 0.03015, wall_thickness: 0.004 }
  - { start: [15.5, 3.4, 0.15], end: [15.5, 3.4, 2.6], outer_radius: 0.04445, wall_thickness: 0.005 }
elbows:
  - { start: [14.63, 1.0, 2.45], direction_in: [1, 0, 0], direction_out: [0, 1, 0], bend_radius: 0.17, outer_radius: 0.05715, wall_thickness: 0.006 }
