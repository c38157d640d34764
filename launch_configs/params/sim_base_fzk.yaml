# sim_base scenario: the FZK-Haus ground floor (BIM map from ../shared) with what the BIM does
# not know: five hidden obstacles of 0.3-0.8 m (boxes, one rotated, a cylinder), a person
# crossing the big room, and ten localization faults of >= 10 cm or >= 3 deg (1.5 s each).
# Used by `sim_record`, the sim_base node (parameter `scenario`), the obstacle_mapper tests
# and tests/interop/checks/obstacles.sh. Paths are relative to this file.
map: ../../../shared/data/ifc/reference/AC20-FZK-Haus/00_Erdgeschoss.yaml
world:
  obstacles:
    - box: {center: [4.0, 1.6], size: [0.6, 0.4], yaw: 0.0}
    - cylinder: {center: [7.6, 2.6], radius: 0.2}
    - box: {center: [10.2, 1.4], size: [0.3, 0.3], yaw: 0.0}
    - box: {center: [9.7, 7.2], size: [0.8, 0.5], yaw: 0.5}
    - box: {center: [8.6, 9.6], size: [0.4, 0.4], yaw: 0.3}
  people:
    - {from: [1.2, 3.0], to: [6.0, 3.3], speed: 1.2, radius: 0.15, start_s: 2.0, end_s: 14.0}
start: [1.2, 1.0, 0.0]
# The big room, the corridor, the east room and back. The Ridgeback's 0.96 x 0.80 m footprint
# cannot turn from the 1.15 m corridor into the 0.9 m doors of the north rooms.
route:
  - [2.5, 2.0, 0.0]
  - [6.0, 0.9, 0.0]
  - [9.0, 2.4, 0.0]
  - [10.6, 3.2, 1.5707963]
  - [9.5, 5.2, 3.1415927]
  - [9.9, 9.0, 1.5707963]
  - [8.4, 6.0, -1.5707963]
  - [5.7, 5.1, 3.1415927]
  - [2.1, 5.1, 3.1415927]
  - [3.0, 2.8, -1.5707963]
  - [1.2, 1.0, -1.5707963]
sim:
  seed: 7
  faults:
    - {start_s: 4.0, duration_s: 1.5, dx_m: 0.10}
    - {start_s: 9.0, duration_s: 1.5, dy_m: -0.10}
    - {start_s: 14.0, duration_s: 1.5, dyaw_deg: 3.0}
    - {start_s: 19.0, duration_s: 1.5, dx_m: -0.08, dy_m: 0.08}
    - {start_s: 24.0, duration_s: 1.5, dyaw_deg: -3.5}
    - {start_s: 29.0, duration_s: 1.5, dx_m: 0.12, dy_m: 0.05, dyaw_deg: 1.0}
    - {start_s: 34.0, duration_s: 1.5, dy_m: 0.12}
    - {start_s: 39.0, duration_s: 1.5, dyaw_deg: 4.0}
    - {start_s: 44.0, duration_s: 1.5, dx_m: -0.10, dyaw_deg: -1.0}
    - {start_s: 49.0, duration_s: 1.5, dyaw_deg: 3.0}
