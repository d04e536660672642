# One object of the scene. Its frame: origin at the bottom centre of its bounding box,
# +X is its front, Z up.
uint32 id
string name                       # category plus index, e.g. sofa1
string category                   # e.g. sofa, book stack
geometry_msgs/Pose pose           # pose of the object's origin, world frame
geometry_msgs/Vector3 size        # full extents of the bounding box, object frame
BoxPart[] parts
bool is_dynamic                   # moved by physics (small objects) or static (furniture)
geometry_msgs/Vector3 front       # the object's front direction, world frame
bool has_parent
uint32 parent_id                  # the object this one stands on or in
