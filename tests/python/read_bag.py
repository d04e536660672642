"""Reads a rosbag2 directory with the `rosbags` library and prints what it finds as JSON.

Usage: read_bag.py BAG_DIR
Prints {"topics": {name: {"type": ..., "count": n, "messages": [decoded, ...]}}}, where
each decoded message is a dict of its fields (nested messages as dicts, arrays as lists).
rosbags builds the message classes from the definitions stored in the bag itself, so this
checks bibo's schemas as well as its CDR.
"""
import json
import sys
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader


def plain(value):
    if hasattr(value, "__dataclass_fields__"):
        return {k.rstrip("_"): plain(getattr(value, k)) for k in value.__dataclass_fields__ if k != "__msgtype__"}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def main():
    topics = {}
    with AnyReader([Path(sys.argv[1])]) as reader:
        for conn, _stamp, raw in reader.messages():
            entry = topics.setdefault(conn.topic, {"type": conn.msgtype, "count": 0, "messages": []})
            entry["count"] += 1
            entry["messages"].append(plain(reader.deserialize(raw, conn.msgtype)))
    print(json.dumps({"topics": topics}))


if __name__ == "__main__":
    main()
