# Indoor plumbing: copper and small steel, drains by orientation.
name: bimscan indoor plumbing mapping
rules:
  - name: drain stack
    conditions:
      - { parameter: orientation, operator: "=", value: vertical, logic: AND }
      - { parameter: diameter, operator: ">=", value: 0.075 }
    bim_type: DrainStack
    ifc_class: IfcPipeSegment
    predefined_type: RIGIDSEGMENT
    property_set: Pset_BimscanPipe
    properties: { System: Waste water, Material: Cast iron }
  - name: copper supply
    conditions:
      - { parameter: diameter, operator: "<=", value: 0.055 }
    bim_type: CopperSupplyPipe
    ifc_class: IfcPipeSegment
    predefined_type: RIGIDSEGMENT
    property_set: Pset_BimscanPipe
    properties: { System: Domestic water, Material: Copper }
  - name: other pipe
    bim_type: Pipe
    ifc_class: IfcPipeSegment
    predefined_type: RIGIDSEGMENT
    property_set: Pset_BimscanPipe
    properties: { System: General, Material: Steel }
  - name: bend
    bim_type: Elbow
    ifc_class: IfcPipeFitting
    predefined_type: BEND
    property_set: Pset_BimscanFitting
    properties: { Material: Copper }
