"""An ordinary rclpy user: publishes a std_msgs/String instruction and waits for the reply.

Usage: rclpy_instruction_client.py TEXT [REPLY_TOPIC] [TIMEOUT_S]
Publishes TEXT on /instruction once a second until a std_msgs/String containing TEXT
arrives on REPLY_TOPIC (default /status_text); prints it and exits 0, or exits 1 on timeout.
"""
import sys
import time

import rclpy
from std_msgs.msg import String


def main():
    text = sys.argv[1]
    reply_topic = sys.argv[2] if len(sys.argv) > 2 else "/status_text"
    timeout = float(sys.argv[3]) if len(sys.argv) > 3 else 30.0
    rclpy.init()
    node = rclpy.create_node("rclpy_instruction_client")
    replies = []
    node.create_subscription(String, reply_topic, lambda m: replies.append(m.data), 10)
    pub = node.create_publisher(String, "/instruction", 10)
    deadline = time.monotonic() + timeout
    last_sent = 0.0
    while time.monotonic() < deadline:
        if any(text in r for r in replies):
            print(next(r for r in replies if text in r))
            node.destroy_node()
            rclpy.shutdown()
            return 0
        if time.monotonic() - last_sent > 1.0:
            pub.publish(String(data=text))
            last_sent = time.monotonic()
        rclpy.spin_once(node, timeout_sec=0.1)
    print(f"no reply containing {text!r} on {reply_topic} within {timeout} s; got {replies}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
