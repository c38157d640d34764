# Scan-to-BIM mapping rules (seed paper eq. 11) for general building and plant piping.
# Each rule: conditions over the extracted geometry's parameters, joined by AND / OR
# (AND binds tighter), then the BIM object type and its property set. First match wins.
# Parameters: kind (pipe | elbow), radius, diameter, length (m), nominal (catalogue name or
# ""), orientation (vertical | horizontal | inclined), z_min, z_max (m), angle_deg (elbows),
# inliers, rms_mm.
name: bimscan default pipe mapping
rules:
  - name: vertical riser
    conditions:
      - { parameter: orientation, operator: "=", value: vertical, logic: AND }
      - { parameter: length, operator: ">=", value: 1.0 }
    bim_type: Riser
    ifc_class: IfcPipeSegment
    predefined_type: RIGIDSEGMENT
    property_set: Pset_BimscanPipe
    properties: { System: Riser, Material: Steel }
  - name: large header
    conditions:
      - { parameter: diameter, operator: ">=", value: 0.2 }
    bim_type: HeaderPipe
    ifc_class: IfcPipeSegment
    predefined_type: RIGIDSEGMENT
    property_set: Pset_BimscanPipe
    properties: { System: Process, Material: Carbon steel }
  - name: small branch
    conditions:
      - { parameter: diameter, operator: "<", value: 0.05, logic: OR }
      - { parameter: nominal, operator: "=", value: DN40 }
    bim_type: BranchPipe
    ifc_class: IfcPipeSegment
    predefined_type: RIGIDSEGMENT
    property_set: Pset_BimscanPipe
    properties: { System: Domestic water, Material: Copper }
  - name: general pipe
    bim_type: Pipe
    ifc_class: IfcPipeSegment
    predefined_type: RIGIDSEGMENT
    property_set: Pset_BimscanPipe
    properties: { System: General, Material: Steel }
  - name: right-angle elbow
    conditions:
      - { parameter: angle_deg, operator: ">=", value: 80, logic: AND }
      - { parameter: angle_deg, operator: "<=", value: 100 }
    bim_type: Elbow90
    ifc_class: IfcPipeFitting
    predefined_type: BEND
    property_set: Pset_BimscanFitting
    properties: { Material: Steel }
  - name: 45 degree elbow
    conditions:
      - { parameter: angle_deg, operator: ">=", value: 35, logic: AND }
      - { parameter: angle_deg, operator: "<=", value: 55 }
    bim_type: Elbow45
    ifc_class: IfcPipeFitting
    predefined_type: BEND
    property_set: Pset_BimscanFitting
    properties: { Material: Steel }
  - name: other bend
    bim_type: Bend
    ifc_class: IfcPipeFitting
    predefined_type: BEND
    property_set: Pset_BimscanFitting
    properties: { Material: Steel }
