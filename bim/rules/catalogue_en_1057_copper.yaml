# Copper tubes for water and gas (EN 1057), outside diameter x common wall. Indoor plumbing.
name: EN 1057 copper tube
sizes:
  - { name: Cu12,  outside_diameter_mm: 12.0,  wall_mm: 1.0 }
  - { name: Cu15,  outside_diameter_mm: 15.0,  wall_mm: 1.0 }
  - { name: Cu18,  outside_diameter_mm: 18.0,  wall_mm: 1.0 }
  - { name: Cu22,  outside_diameter_mm: 22.0,  wall_mm: 1.0 }
  - { name: Cu28,  outside_diameter_mm: 28.0,  wall_mm: 1.0 }
  - { name: Cu35,  outside_diameter_mm: 35.0,  wall_mm: 1.2 }
  - { name: Cu42,  outside_diameter_mm: 42.0,  wall_mm: 1.2 }
  - { name: Cu54,  outside_diameter_mm: 54.0,  wall_mm: 1.5 }
  - { name: Cu64,  outside_diameter_mm: 64.0,  wall_mm: 2.0 }
  - { name: Cu76,  outside_diameter_mm: 76.1,  wall_mm: 2.0 }
  - { name: Cu89,  outside_diameter_mm: 88.9,  wall_mm: 2.0 }
  - { name: Cu108, outside_diameter_mm: 108.0, wall_mm: 2.5 }
