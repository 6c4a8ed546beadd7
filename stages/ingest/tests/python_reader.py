#!/usr/bin/env python3
"""Decode springwing raw logs with the official Python MCAP reader.

Usage: python_reader.py FILE.mcap [FILE.mcap ...]

For each file: checks the summary, reads the `springwing.trial` metadata,
decodes every message with mcap-protobuf-support (schema from the embedded
FileDescriptorSet) and prints one JSON line per file with the per-channel
sample counts, first/last times and the sum of the raw values, so the caller
can compare with what it wrote. Exits non-zero on any failure.
"""
import json
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def check(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None, "no summary section"
        assert summary.chunk_indexes, "no chunk indexes"
        for ci in summary.chunk_indexes:
            assert ci.compression == "zstd", ci.compression
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        trial = meta["springwing.trial"]
        chans = {}
        for schema, channel, message, proto in reader.iter_decoded_messages():
            c = chans.setdefault(
                channel.topic,
                {"schema": schema.name, "n": 0, "first_ns": None, "last_ns": None, "sum": 0.0},
            )
            times = list(proto.time_ns)
            vals = list(proto.counts) if schema.name.endswith("EncoderSamples") else list(proto.value)
            assert len(times) == len(vals)
            if c["first_ns"] is None:
                c["first_ns"] = times[0]
            c["last_ns"] = times[-1]
            c["n"] += len(vals)
            c["sum"] += float(sum(vals))
    return {"file": path, "trial_id": trial["trial_id"], "twin_seed": trial.get("twin_seed"),
            "channels": chans}


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    for p in sys.argv[1:]:
        print(json.dumps(check(p), sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
