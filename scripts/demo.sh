#!/usr/bin/env bash
# The backbone demo on a fresh machine: builds bibo, launches the demo graph, sends an
# instruction from the real rclpy (a std_msgs/String on /instruction), prints the reply,
# and records the exchange into a rosbag2 bag that it then describes.
#   scripts/demo.sh ["instruction text"]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
text=${1:-have a rest}
scripts/setup-python.sh
cargo build -q -p bibo
bibo=target/debug/bibo
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-42} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
out=runs/demo-$(date +%Y%m%d-%H%M%S)
mkdir -p runs

"$bibo" launch launch_yaml/demo.launch.yaml &
launch=$!
"$bibo" bag record -o "$out" /instruction /agent_status /status_text &
record=$!
trap 'kill -INT $record $launch 2>/dev/null || true; wait 2>/dev/null || true' EXIT
sleep 2

echo "== rclpy publishes \"$text\" on /instruction and waits for /status_text"
.venv/bin/python tests/python/rclpy_instruction_client.py "$text"
echo "== the same through bibo's own tools: bibo topic pub, bibo topic echo /agent_status"
"$bibo" topic echo /agent_status -n 1 --timeout 20 &
echo_pid=$!
sleep 1
"$bibo" topic pub /instruction std_msgs/msg/String "{data: \"$text, please\"}"
wait $echo_pid
sleep 1
kill -INT $record; wait $record || true
echo "== the recorded bag ($out)"
"$bibo" bag info "$out"
