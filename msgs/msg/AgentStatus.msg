# The agent's state for the planner: where it is, what it holds, how its actions are going.
uint8 STATE_IDLE=0
uint8 STATE_NAVIGATING=1
uint8 STATE_INTERACTING=2
uint8 STATE_FAILED=3

std_msgs/Header header
uint32 frame                      # simulation frame index
uint8 state                       # STATE_*
geometry_msgs/Pose agent_pose     # pelvis pose, world frame
ActionStatus[] actions
string[] held_objects
string message                    # human-readable status, e.g. a planning failure
