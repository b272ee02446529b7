"""Reads a bag directory written by auv_bag with `rosbags` through its metadata.yaml
(as a rosbag2 user would), registering the message types from the bag's own schemas,
and checks metadata.yaml's version-9 fields and every field of every message of the
sample bag.

    python bag_read_rosbags.py BAG_DIR STEPS   # prints a JSON summary; exit 1 on failure
"""
import collections
import json
import pathlib
import sys

import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

import bag_sample


def main(bag, steps):
    bag = pathlib.Path(bag)
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap', meta
    assert meta['ros_distro'] == 'jazzy'
    expected = bag_sample.counts(steps)
    assert meta['message_count'] == sum(expected.values())
    for t in meta['topics_with_message_count']:
        tm = t['topic_metadata']
        assert t['message_count'] == expected[tm['name']], t
        assert tm['type'] == bag_sample.TYPES[tm['name']]
        assert tm['serialization_format'] == 'cdr'
        assert tm['type_description_hash'].startswith('RIHS01_')
        assert tm['offered_qos_profiles'][0]['durability'] == 'volatile'
    assert sum(f['message_count'] for f in meta['files']) == meta['message_count']

    counts = collections.Counter()
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([bag], default_typestore=typestore) as reader:
        for connection, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            bag_sample.check(connection.topic, msg, timestamp)
            counts[connection.topic] += 1
    assert dict(counts) == expected, (dict(counts), expected)
    print(json.dumps({'reader': 'rosbags', 'messages': sum(counts.values())}))


if __name__ == '__main__':
    main(sys.argv[1], int(sys.argv[2]))
