# What physics actually did in one frame, published by the simulator at 20 fps.
std_msgs/Header header
uint32 frame                      # simulation frame index (20 fps)
string[] joint_names              # joint order (HumanML3D, 22 joints)
float32[] joint_positions         # len(joint_names) x 3, world frame, metres
geometry_msgs/Pose root_pose      # pelvis pose, world frame
Contact[] contacts
ObjectPose[] objects              # poses of the dynamic objects
string[] held_objects             # objects currently held by the hands
bool fallen                       # the humanoid fell (pelvis too low or torso tilted)
