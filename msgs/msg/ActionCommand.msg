# One action planned by the instruction compiler, sent to the state machine.
# Positions and directions are in the anchor object's frame (origin at the bottom centre of
# its bounding box, +X its front, Z up); the state machine converts them to the world.

uint8 OP_START=0
uint8 OP_STOP=1

uint8 TYPE_CONTACT=0
uint8 TYPE_NON_CONTACT=1
uint8 TYPE_DISTAL=2
uint8 TYPE_MANIPULATION=3

std_msgs/Header header
string id                         # unique action id, used by stop and in the agent status
uint8 op                          # OP_START or OP_STOP
string caption                    # motion caption, e.g. "A person sits down on the sofa."
uint8 interaction_type            # TYPE_*
string target_object              # object acted upon, empty for object-free actions
string at_object                  # object the action happens at, empty if none
string by_object                  # object used as a tool, empty if none
string anchor_object              # object whose frame the positions below use, empty for world
bool has_location
geometry_msgs/Point location      # where the agent stands (pelvis on the floor)
bool has_facing
geometry_msgs/Vector3 facing      # direction the agent faces, on the floor plane
JointTarget[] joint_targets       # key-joint targets, in the anchor frame
bool use_ik                       # refine the hands with IK towards their targets
