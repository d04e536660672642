"""Independent check of bibo's CDR encoding with the `rosbags` library.

rosbags builds its message classes from `.msg` text (bibo_msgs from this repository's
msg/ and srv/ files, standard types from its own ROS 2 kilted store), so agreement here
means an rclpy peer reads and writes the same bytes as bibo.

Usage: cdr_crosscheck.py SAMPLES_JSON OUT_JSON
  SAMPLES_JSON: [{"type": ..., "cdr": hex, "json": {...}}, ...] written by the Rust test.
  OUT_JSON: the same list with "cdr" re-encoded by rosbags from "json".
Exits non-zero, naming the type and field, on the first disagreement.
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Nodetype

MSGS = Path(__file__).resolve().parents[2] / "msgs"
FLOAT_TYPES = {"float32", "float64"}
NUMPY_DTYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
    "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
    "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64,
}


def make_typestore():
    store = get_typestore(Stores.ROS2_KILTED)
    types = {}
    for f in sorted((MSGS / "msg").glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"bibo_msgs/msg/{f.stem}"))
    for f in sorted((MSGS / "srv").glob("*.srv")):
        request, response = f.read_text().split("\n---\n")
        for part, text in (("Request", request), ("Response", response)):
            # rosbags files a parsed type under pkg/srv/msg/Name; ROS 2 names it pkg/srv/Name.
            (parsed,) = get_types_from_msg(text, f"bibo_msgs/srv/{f.stem}_{part}").values()
            types[f"bibo_msgs/srv/{f.stem}_{part}"] = parsed
    store.register(types)
    return store


def field_name(name):
    # rosbags appends '_' to names that are Python keywords; serde renames Marker.type_ to "type".
    return name[:-1] if name.endswith("_") else name


def compare(store, typename, msg, expected, path):
    """Compares a rosbags message with the JSON the Rust side serialised, recursively."""
    for name, (kind, desc) in store.fielddefs[typename][1]:
        key = field_name(name)
        where = f"{path}.{key}"
        if key not in expected:
            sys.exit(f"{where}: missing in the Rust JSON")
        compare_value(store, kind, desc, getattr(msg, name), expected[key], where)


def compare_value(store, kind, desc, got, want, where):
    if kind == Nodetype.BASE:
        prim = desc[0]
        if prim in FLOAT_TYPES:
            dtype = NUMPY_DTYPES[prim]
            if dtype(got) != dtype(want) and not (math.isnan(got) and math.isnan(want)):
                sys.exit(f"{where}: rosbags read {got!r}, Rust wrote {want!r}")
        elif got != want:
            sys.exit(f"{where}: rosbags read {got!r}, Rust wrote {want!r}")
    elif kind == Nodetype.NAME:
        compare(store, desc, got, want, where)
    else:  # ARRAY or SEQUENCE: desc = ((kind, desc), length)
        (ekind, edesc), _ = desc
        got = list(got)
        if len(got) != len(want):
            sys.exit(f"{where}: rosbags read {len(got)} elements, Rust wrote {len(want)}")
        for i, (g, w) in enumerate(zip(got, want)):
            compare_value(store, ekind, edesc, g, w, f"{where}[{i}]")


def build(store, typename, data):
    """Builds a rosbags message from the JSON form, independently of the Rust encoder."""
    cls = store.types[typename]
    kwargs = {}
    for name, (kind, desc) in store.fielddefs[typename][1]:
        kwargs[name] = build_value(store, kind, desc, data[field_name(name)])
    return cls(**kwargs)


def build_value(store, kind, desc, value):
    if kind == Nodetype.BASE:
        return value
    if kind == Nodetype.NAME:
        return build(store, desc, value)
    (ekind, edesc), _ = desc
    if ekind == Nodetype.BASE and edesc[0] in NUMPY_DTYPES:
        return np.array(value, dtype=NUMPY_DTYPES[edesc[0]])
    return [build_value(store, ekind, edesc, v) for v in value]


def main():
    samples = json.loads(Path(sys.argv[1]).read_text())
    store = make_typestore()
    out = []
    for s in samples:
        typename = s["type"]
        msg = store.deserialize_cdr(bytes.fromhex(s["cdr"]), typename)
        compare(store, typename, msg, s["json"], typename)
        again = store.serialize_cdr(build(store, typename, s["json"]), typename)
        out.append({"type": typename, "cdr": bytes(again).hex()})
        print(f"ok {typename}")
    Path(sys.argv[2]).write_text(json.dumps(out))


if __name__ == "__main__":
    main()
