"""An independent DDS peer (Eclipse Cyclone DDS, no ROS at all) that speaks to bibo.

Usage: cyclone_instruction_client.py TEXT [TIMEOUT_S]
Writes TEXT on the DDS topic rt/instruction (ROS 2's /instruction) as
std_msgs::msg::dds_::String_ until a sample containing TEXT arrives on rt/status_text.
Cyclone is configured for loopback only (no multicast, peer 127.0.0.1).
"""
import os
import sys
import time
from dataclasses import dataclass

LOOPBACK = """<CycloneDDS><Domain id="any"><General><Interfaces>
<NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast>
</General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
<Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>"""
os.environ["CYCLONEDDS_URI"] = LOOPBACK

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


@dataclass
class String_(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str


def main():
    text = sys.argv[1]
    timeout = float(sys.argv[2]) if len(sys.argv) > 2 else 30.0
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(100))
    writer = DataWriter(dp, Topic(dp, "rt/instruction", String_), qos)
    reader = DataReader(dp, Topic(dp, "rt/status_text", String_), qos)
    deadline = time.monotonic() + timeout
    last_sent = 0.0
    while time.monotonic() < deadline:
        for sample in reader.take(N=100):
            if isinstance(sample, String_) and text in sample.data:
                print(sample.data)
                return 0
        if time.monotonic() - last_sent > 1.0:
            writer.write(String_(data=text))
            last_sent = time.monotonic()
        time.sleep(0.05)
    print(f"no reply containing {text!r} within {timeout} s", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
