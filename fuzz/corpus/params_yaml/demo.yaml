# Parameters of the backbone demo graph (ROS 2 params format).
/**:
  ros__parameters:
    use_sim_time: false
relay:
  ros__parameters:
    prefix: "received instruction:"
