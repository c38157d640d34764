# What stands on the default site that the BIM does not know (sim_base world format).
# The demo's simulated lidar drive and FARO scans see these; the IFC map does not.
obstacles:
  - !box { center: [3.0, 8.2], size: [1.2, 1.0], yaw: 0.3 }    # pallet of plasterboard, room C
  - !box { center: [4.0, 1.6], size: [0.8, 1.6] }            # stacked profiles, room A
  - !cylinder { center: [13.5, 8.0], radius: 0.4 }             # waste bin, room D
people:
  - { from: [1.0, 5.0], to: [15.0, 5.0], speed: 0.8, start_s: 5.0 }
