"""Writes a small rosbag2 (MCAP) bag with the `rosbags` library, as an independent writer.

Usage: write_bag.py BAG_DIR N
Writes N std_msgs/String messages on /instruction ("instruction 0" ...) 50 ms apart.
"""
import sys
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore


def main():
    store = get_typestore(Stores.ROS2_KILTED)
    String = store.types["std_msgs/msg/String"]
    n = int(sys.argv[2])
    with Writer(Path(sys.argv[1]), version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/instruction", String.__msgtype__, typestore=store)
        for i in range(n):
            data = store.serialize_cdr(String(data=f"instruction {i}"), String.__msgtype__)
            writer.write(conn, 1_000_000_000 + i * 50_000_000, data)


if __name__ == "__main__":
    main()
