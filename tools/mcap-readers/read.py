#!/usr/bin/env python3
"""Count the messages per channel topic of an MCAP log with the Python `mcap` package.

`mcap.reader.make_reader(f)` on a seekable file is its SeekingReader: it reads the
summary and the chunk indexes, and `iter_messages()` decompresses every chunk (zstd
through `zstandard`, chunk CRCs checked) and yields its messages in log-time order.
Prints one JSON object:

    {"reader": "...", "chunks": N, "channels": {TOPIC: MESSAGES, ...}}

with every channel of the summary, 0 for one without messages. Exit status 1, and the
reader's own error on stderr, when the file cannot be read to its end.

Usage: python3 read.py LOG.mcap
"""

import json
import sys

import mcap
from mcap.reader import make_reader


def main(argv):
    if len(argv) != 1:
        print("usage: python3 read.py LOG.mcap", file=sys.stderr)
        return 2
    path = argv[0]
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        counts = {}
        chunks = None
        if summary is not None:
            chunks = len(summary.chunk_indexes)
            for channel in summary.channels.values():
                counts.setdefault(channel.topic, 0)
        previous = -1
        for _schema, channel, message in reader.iter_messages():
            if message.log_time < previous:
                raise RuntimeError(
                    f"iter_messages() went back in time: {message.log_time} ns after "
                    f"{previous} ns ({channel.topic})"
                )
            previous = message.log_time
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    out = {
        "reader": f"mcap {mcap.__version__} (Python) make_reader().iter_messages()",
        "chunks": chunks,
        "channels": dict(sorted(counts.items())),
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except Exception as e:  # noqa: BLE001 - any failure of the reader is the answer
        path = sys.argv[1] if len(sys.argv) > 1 else ""
        print(f"error: mcap (Python): {path}: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(1)
