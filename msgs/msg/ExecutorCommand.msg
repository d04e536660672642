# What the motion executor should do now, from the state machine. World frame (Z up).
std_msgs/Header header
uint32 command_id                 # increases with every new command
string caption                    # e.g. "A person is walking."
bool has_location
geometry_msgs/Point location      # target root location on the floor
bool has_facing
geometry_msgs/Vector3 facing      # target facing direction on the floor plane
bool has_speed
float32 speed                     # target root speed, m/s
JointTarget[] joint_targets       # key-joint targets in the world frame
bool use_ik                       # refine the hands with IK towards their targets
