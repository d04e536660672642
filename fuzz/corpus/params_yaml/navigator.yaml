# Parameters of the navigator node (paper section C.4), ROS 2 params format.
navigator:
  ros__parameters:
    map_resolution: 512        # cells per side of the square obstacle map
    object_padding: 0.1        # metres added around each object footprint
    hanging_min_bottom: 1.0    # objects whose bottom is this high (m) do not block
    repulsion_ratio: 0.2       # alpha: step cost far from obstacles, (0, 1]; 1 = no repulsion
    repulsion_distance: 1.0    # beta: metres within which obstacles raise the step cost
    repulsion_scale: 1.0       # gamma: scale on the obstacle distance (m) before comparing with beta
    simplify_tolerance: 0.05   # metres, Ramer-Douglas-Peucker tolerance on the dense path
    shortcut_clearance: 0.5    # metres a shortcut segment must keep from obstacles
