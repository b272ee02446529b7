"""Times the Python `mcap` reader over one MCAP file (every message's raw bytes, no
CDR decoding, as auv_bag's read benchmark does), for `cargo bench -p auv_bag`.

    python bench_read_mcap.py FILE     # prints {"seconds", "messages", "bytes"} as JSON
"""
import json
import sys
import time

from mcap.reader import make_reader


def main(path):
    start = time.perf_counter()
    messages = 0
    size = 0
    with open(path, 'rb') as f:
        for _, _, message in make_reader(f).iter_messages():
            messages += 1
            size += len(message.data)
    print(json.dumps({'seconds': time.perf_counter() - start, 'messages': messages,
                      'bytes': size}))


if __name__ == '__main__':
    main(sys.argv[1])
