# The root assist in one frame, published by the simulator at 20 fps: the external spring
# ("hand of god") that pulls the pelvis towards the reference root in place of a learned
# balance policy. Averaged over the frame's physics substeps. Divide by body_weight for body
# weights: +z holds the body up, -z presses it down.
std_msgs/Header header
uint32 frame                      # simulation frame index, as in /feedback
geometry_msgs/Vector3 force       # force on the pelvis, newtons, world frame
geometry_msgs/Vector3 torque      # torque on the pelvis, newton-metres, world frame
float32 body_weight               # the humanoid's weight (mass x g), newtons
