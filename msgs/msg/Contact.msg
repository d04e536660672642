# A contact between a body part of the humanoid and an object (or the floor).
uint8 body                        # joint index of the body part (HumanML3D order)
string object                     # object name; "floor" or "wall" for the room
geometry_msgs/Point point         # contact point, world frame
geometry_msgs/Vector3 force       # force on the body part from the object, newtons
