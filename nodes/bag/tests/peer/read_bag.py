"""Independent readers for bimscan-bag tests: PyPI `mcap` + `mcap-ros2-support`, and `rosbags`.

Usage: read_bag.py BAG_FOLDER MCAP_FILE EXPECTED.json
EXPECTED: {"topic": {"type": "pkg/msg/T", "messages": [{"log_time": ns, "publish_time": ns, "value": {...}}]}}
Decodes every message with both libraries and compares field by field; prints a JSON report
{"mcap_ros2": {"checked": n, "mismatches": [...]}, "rosbags": {...}} and exits 0.
"""
import json
import sys
from pathlib import Path

import numpy as np


def plain(v):
    """Decoded message object -> JSON-like value."""
    if isinstance(v, (bytes, bytearray, memoryview)):
        return list(bytes(v))
    if isinstance(v, np.ndarray):
        return [plain(x) for x in v.tolist()]
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, (bool, int, float, str)) or v is None:
        return v
    names = getattr(v, '__slots__', None) or [k for k in vars(v) if not k.startswith('_')]
    return {k: plain(getattr(v, k)) for k in names if k != '__msgtype__'}


def diff(a, b, path=''):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in a:
            if k not in b:
                if k == 'structure_needs_at_least_one_member':
                    continue  # mcap_ros2 hides the IDL placeholder member of empty messages
                return f'{path}.{k}: missing'
            d = diff(a[k], b[k], f'{path}.{k}')
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f'{path}: length {len(a)} != {len(b)}'
        for i, (x, y) in enumerate(zip(a, b)):
            d = diff(x, y, f'{path}[{i}]')
            if d:
                return d
        return None
    if isinstance(a, int) and isinstance(b, int) and (a - b) % 256 == 0 and abs(a - b) == 256:
        return None  # `byte` read as signed by rosbags: same wire byte
    return None if a == b else f'{path}: {a!r} != {b!r}'


def check_mcap_ros2(mcap_file, expected):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    seen = {t: 0 for t in expected}
    mismatches = []
    with open(mcap_file, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        if header.profile != 'ros2':
            mismatches.append(f'profile {header.profile!r}')
        for schema, channel, message, ros_msg in reader.iter_decoded_messages(log_time_order=False):
            exp = expected[channel.topic]
            if schema.encoding != 'ros2msg' or channel.message_encoding != 'cdr':
                mismatches.append(f'{channel.topic}: encodings {schema.encoding}/{channel.message_encoding}')
            if 'offered_qos_profiles' not in channel.metadata:
                mismatches.append(f'{channel.topic}: no offered_qos_profiles')
            i = seen[channel.topic]
            seen[channel.topic] += 1
            want = exp['messages'][i]
            if message.log_time != want['log_time'] or message.publish_time != want['publish_time']:
                mismatches.append(f'{channel.topic}[{i}]: times {message.log_time}/{message.publish_time}')
            d = diff(want['value'], plain(ros_msg))
            if d:
                mismatches.append(f'{channel.topic}[{i}] ({exp["type"]}): {d}')
    for t, n in seen.items():
        if n != len(expected[t]['messages']):
            mismatches.append(f'{t}: {n} messages read, {len(expected[t]["messages"])} written')
    return {'checked': sum(seen.values()), 'mismatches': mismatches}


def check_rosbags(folder, expected):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    seen = {t: 0 for t in expected}
    mismatches = []
    with AnyReader([Path(folder)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, timestamp, raw in reader.messages():
            exp = expected[conn.topic]
            i = seen[conn.topic]
            seen[conn.topic] += 1
            want = exp['messages'][i]
            if timestamp != want['log_time']:
                mismatches.append(f'{conn.topic}[{i}]: timestamp {timestamp}')
            if conn.msgtype != exp['type']:
                mismatches.append(f'{conn.topic}: type {conn.msgtype}')
            d = diff(want['value'], plain(reader.deserialize(raw, conn.msgtype)))
            if d:
                mismatches.append(f'{conn.topic}[{i}] ({exp["type"]}): {d}')
    for t, n in seen.items():
        if n != len(expected[t]['messages']):
            mismatches.append(f'{t}: {n} messages read, {len(expected[t]["messages"])} written')
    return {'checked': sum(seen.values()), 'mismatches': mismatches}


def main():
    folder, mcap_file, expected_path = sys.argv[1:4]
    expected = json.load(open(expected_path))
    print(json.dumps({'mcap_ros2': check_mcap_ros2(mcap_file, expected), 'rosbags': check_rosbags(folder, expected)}))


main()
