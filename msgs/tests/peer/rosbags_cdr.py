"""Independent CDR peer for bimscan-msgs tests: the pinned `rosbags` serializer.

Usage: rosbags_cdr.py CASES.json OUT.json
CASES: [{"type": "pkg/msg/Name", "schema": "<ros2msg text>", "value": {...}, "cdr": "<hex>"}]
OUT:   [{"type": ..., "cdr": "<hex rosbags serialized value>", "decoded": {... rosbags decoding of cases.cdr}}]
Standard types use rosbags' own ROS 2 Jazzy definitions (not ours); types rosbags does not ship
(bimscan_msgs, nav2_msgs, service and action parts) are registered from the schema text.
"""
import json
import sys

import numpy as np
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.interfaces import Nodetype

NP = {
    'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'int8': np.int8, 'uint8': np.uint8,
    'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
    'int64': np.int64, 'uint64': np.uint64, 'float32': np.float32, 'float64': np.float64,
}

ts = get_typestore(Stores.ROS2_JAZZY)


def build(typename, value):
    _, fields = ts.fielddefs[typename]
    return ts.types[typename](**{name: conv(nt, det, value[name]) for name, (nt, det) in fields})


def conv(nt, det, v):
    if nt == Nodetype.BASE:
        # rosbags packs a scalar `byte` as signed (ROS 1 habit); ROS 2 `byte` is an octet.
        # Same wire byte either way.
        return v - 256 if det[0] == 'byte' and v > 127 else v
    if nt == Nodetype.NAME:
        return build(det, v)
    (ent, edet), _ = det
    if ent == Nodetype.BASE and edet[0] != 'string':
        return np.array(v, dtype=NP[edet[0]])
    return [conv(ent, edet, x) for x in v]


def to_json(typename, msg):
    _, fields = ts.fielddefs[typename]
    return {name: unconv(nt, det, getattr(msg, name)) for name, (nt, det) in fields}


def unconv(nt, det, v):
    if nt == Nodetype.BASE:
        v = v.item() if hasattr(v, 'item') else v
        return v & 0xFF if det[0] == 'byte' else v
    if nt == Nodetype.NAME:
        return to_json(det, v)
    (ent, edet), _ = det
    if ent == Nodetype.BASE and edet[0] != 'string':
        mask = 0xFF if edet[0] == 'byte' else None
        return [x.item() & mask if mask else x.item() for x in np.asarray(v)]
    return [unconv(ent, edet, x) for x in v]


def alias(typename):
    """rosbags only knows `pkg/msg/X` names: file service and action parts as such."""
    pkg, _, name = typename.split('/')
    return f'{pkg}/msg/{name}'


def main():
    cases = json.load(open(sys.argv[1]))
    for c in cases:
        c['alias'] = alias(c['type'])
        if c['alias'] not in ts.fielddefs:
            typs = get_types_from_msg(c['schema'], c['alias'])
            ts.register({k: v for k, v in typs.items() if k not in ts.fielddefs})
    out = []
    for c in cases:
        t = c['alias']
        ours = bytes.fromhex(c['cdr'])
        try:
            theirs = bytes(ts.serialize_cdr(build(t, c['value']), t))
        except Exception as e:
            raise SystemExit(f'rosbags cannot serialize {t}: {e!r}')
        decoded = to_json(t, ts.deserialize_cdr(ours, t))
        out.append({'type': c['type'], 'cdr': theirs.hex(), 'decoded': decoded})
    json.dump(out, open(sys.argv[2], 'w'))


main()
