# Nominal pipe sizes, outside diameters per ASME B36.10M / ISO 6708 (DN) with NPS names.
# Wall: schedule 40 (STD) where defined. Used by ScanToGeometry to snap fitted radii.
name: ASME B36.10M (DN / NPS), schedule 40 walls
sizes:
  - { name: DN8,   nps: '1/4"',   outside_diameter_mm: 13.7,  wall_mm: 2.24 }
  - { name: DN10,  nps: '3/8"',   outside_diameter_mm: 17.1,  wall_mm: 2.31 }
  - { name: DN15,  nps: '1/2"',   outside_diameter_mm: 21.3,  wall_mm: 2.77 }
  - { name: DN20,  nps: '3/4"',   outside_diameter_mm: 26.7,  wall_mm: 2.87 }
  - { name: DN25,  nps: '1"',     outside_diameter_mm: 33.4,  wall_mm: 3.38 }
  - { name: DN32,  nps: '1-1/4"', outside_diameter_mm: 42.2,  wall_mm: 3.56 }
  - { name: DN40,  nps: '1-1/2"', outside_diameter_mm: 48.3,  wall_mm: 3.68 }
  - { name: DN50,  nps: '2"',     outside_diameter_mm: 60.3,  wall_mm: 3.91 }
  - { name: DN65,  nps: '2-1/2"', outside_diameter_mm: 73.0,  wall_mm: 5.16 }
  - { name: DN80,  nps: '3"',     outside_diameter_mm: 88.9,  wall_mm: 5.49 }
  - { name: DN90,  nps: '3-1/2"', outside_diameter_mm: 101.6, wall_mm: 5.74 }
  - { name: DN100, nps: '4"',     outside_diameter_mm: 114.3, wall_mm: 6.02 }
  - { name: DN125, nps: '5"',     outside_diameter_mm: 141.3, wall_mm: 6.55 }
  - { name: DN150, nps: '6"',     outside_diameter_mm: 168.3, wall_mm: 7.11 }
  - { name: DN200, nps: '8"',     outside_diameter_mm: 219.1, wall_mm: 8.18 }
  - { name: DN250, nps: '10"',    outside_diameter_mm: 273.0, wall_mm: 9.27 }
  - { name: DN300, nps: '12"',    outside_diameter_mm: 323.8, wall_mm: 10.31 }
  - { name: DN350, nps: '14"',    outside_diameter_mm: 355.6, wall_mm: 11.13 }
  - { name: DN400, nps: '16"',    outside_diameter_mm: 406.4, wall_mm: 12.70 }
  - { name: DN450, nps: '18"',    outside_diameter_mm: 457.0, wall_mm: 14.27 }
  - { name: DN500, nps: '20"',    outside_diameter_mm: 508.0, wall_mm: 15.09 }
  - { name: DN600, nps: '24"',    outside_diameter_mm: 610.0, wall_mm: 17.48 }
