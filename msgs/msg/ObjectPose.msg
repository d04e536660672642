# The pose of one scene object.
string name
geometry_msgs/Pose pose           # pose of the object's origin, world frame
