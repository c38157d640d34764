# sim_base scenario held out from tuning: the Duplex_A level 1 (BIM map from ../shared), its
# south rooms, five other hidden obstacles (0.3-0.6 m, two rotated boxes, two cylinders), a
# person, and faults of other sizes and directions than the FZK scenario's, another seed.
# Paths are relative to this file.
map: ../../../shared/data/ifc/reference/Duplex_A_20110907/01_Level_1.yaml
world:
  obstacles:
    - box: {center: [2.8, -13.8], size: [0.5, 0.35], yaw: 0.9}
    - cylinder: {center: [3.5, -10.95], radius: 0.15}
    - box: {center: [7.8, -14.0], size: [0.3, 0.6], yaw: 0.0}
    - cylinder: {center: [1.0, -17.0], radius: 0.25}
    - box: {center: [4.6, -14.4], size: [0.4, 0.4], yaw: 0.4}
  people:
    - {from: [0.9, -11.2], to: [3.0, -11.4], speed: 1.0, radius: 0.18, start_s: 2.0, end_s: 15.0}
start: [2.0, -16.0, 0.0]
route:
  - [4.5, -15.9, 0.0]
  - [4.5, -12.2, 1.5707963]
  - [7.3, -12.2, 0.0]
  - [7.3, -15.5, -1.5707963]
  - [7.3, -12.2, 1.5707963]
  - [1.5, -11.6, 3.1415927]
  - [1.6, -15.0, -1.5707963]
  - [3.0, -16.3, 0.0]
sim:
  seed: 23
  faults:
    - {start_s: 5.0, duration_s: 2.0, dx_m: -0.15}
    - {start_s: 10.0, duration_s: 1.0, dyaw_deg: -5.0}
    - {start_s: 14.0, duration_s: 2.0, dx_m: 0.07, dy_m: -0.07}
    - {start_s: 19.0, duration_s: 1.5, dyaw_deg: 3.2}
    - {start_s: 24.0, duration_s: 1.5, dy_m: 0.11, dyaw_deg: -1.5}
    - {start_s: 29.0, duration_s: 2.0, dx_m: 0.20}
    - {start_s: 34.0, duration_s: 1.5, dyaw_deg: -3.0}
    - {start_s: 38.0, duration_s: 1.5, dy_m: -0.10}
