# The scene the simulator loaded; published once, transient-local.
uint8 ROOM_LIVING_ROOM=0
uint8 ROOM_BEDROOM=1

std_msgs/Header header
string name
uint8 room_type                   # ROOM_*
geometry_msgs/Point[] floor       # floor polygon on z = 0, counter-clockwise
float32 wall_height
SceneObject[] objects
