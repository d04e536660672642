"""A user of `bibo run --live` from rclpy: publishes one instruction once the graph listens
on /instruction, then waits for a /status_text line containing EXPECT.

Usage: rclpy_live_user.py TEXT EXPECT [TIMEOUT_S]
Prints the matching line and exits 0, or exits 1 on timeout.
"""
import sys
import time

import rclpy
from std_msgs.msg import String


def main():
    text, expect = sys.argv[1], sys.argv[2]
    timeout = float(sys.argv[3]) if len(sys.argv) > 3 else 60.0
    rclpy.init()
    node = rclpy.create_node("rclpy_live_user")
    lines = []
    node.create_subscription(String, "/status_text", lambda m: lines.append(m.data), 100)
    pub = node.create_publisher(String, "/instruction", 10)
    deadline = time.monotonic() + timeout
    sent = False
    while time.monotonic() < deadline:
        if not sent and pub.get_subscription_count() > 0:
            time.sleep(0.5)  # a sample sent right after matching can be late
            pub.publish(String(data=text))
            sent = True
        match = next((l for l in lines if expect in l), None)
        if sent and match:
            print(match)
            return 0
        rclpy.spin_once(node, timeout_sec=0.1)
    print(f"sent={sent}; no /status_text containing {expect!r} within {timeout} s; "
          f"last: {lines[-3:]}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
