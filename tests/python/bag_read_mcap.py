"""Reads a bag directory written by auv_bag with the Python `mcap` reader and
`mcap-ros2-support` decoder (independent of us and of rosbag2), checks the rosbag2
layout (profile, schema and channel encodings, channel metadata) and every field of
every message of the sample bag.

    python bag_read_mcap.py BAG_DIR STEPS      # prints a JSON summary; exit 1 on failure
"""
import collections
import json
import pathlib
import sys

import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

import bag_sample


def main(bag, steps):
    files = sorted(pathlib.Path(bag).glob('*.mcap'),
                   key=lambda p: int(p.stem.rsplit('_', 1)[1]))
    assert files, f'no .mcap files in {bag}'
    counts = collections.Counter()
    for path in files:
        with path.open('rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            header = reader.get_header()
            assert header.profile == 'ros2', header
            summary = reader.get_summary()
            for schema in summary.schemas.values():
                assert schema.encoding == 'ros2msg', schema
            for channel in summary.channels.values():
                assert channel.message_encoding == 'cdr'
                schema = summary.schemas[channel.schema_id]
                assert schema.name == bag_sample.TYPES[channel.topic], (channel, schema)
                assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
                qos = yaml.safe_load(channel.metadata['offered_qos_profiles'])
                assert qos[0]['history'] == 'keep_last' and qos[0]['reliability'] == 'reliable'
            names = [m.name for m in reader.iter_metadata()]
            assert 'rosbag2' in names, names
            for schema, channel, message, decoded in reader.iter_decoded_messages():
                bag_sample.check(channel.topic, decoded, message.log_time, message.publish_time)
                counts[channel.topic] += 1
    expected = bag_sample.counts(steps)
    assert dict(counts) == expected, (dict(counts), expected)
    print(json.dumps({'reader': 'mcap', 'files': len(files), 'messages': sum(counts.values())}))


if __name__ == '__main__':
    main(sys.argv[1], int(sys.argv[2]))
