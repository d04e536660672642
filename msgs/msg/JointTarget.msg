# A target position for one key joint. A command's list of targets is its joint mask:
# joints not listed are free.
uint8 joint                       # joint index in the HumanML3D 22-joint order (0 pelvis ... 21 right wrist)
geometry_msgs/Point position      # target position (frame given by the carrying message)
bool exert_force                  # the interaction pushes on the object (contact with force)
string object                     # object the joint interacts with, empty if none
