# One named box of an object, in the object frame.
string name                       # e.g. seat, backrest, mattress, screen
geometry_msgs/Point center
geometry_msgs/Vector3 size        # full extents
