# A chunk of full-body reference motion: joint positions in the world frame (Z up).
std_msgs/Header header
uint32 command_id                 # the executor command this motion answers
uint32 start_frame                # simulation frame index of the first frame
float32 fps                       # frames per second (20)
string[] joint_names              # joint order of the positions (HumanML3D, 22 joints)
uint32 num_frames
float32[] positions               # num_frames x len(joint_names) x 3, row-major, metres
JointTarget[] joint_targets       # the command's key-joint targets, for IK refinement
bool use_ik                       # whether IK should refine the hands
