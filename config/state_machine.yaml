# Parameters of the state machine node (paper section C.3), ROS 2 params format.
state_machine:
  ros__parameters:
    scene_dir: ""                  # scene directory (scene.json + URDFs); set per run
    navigator_params: config/navigator.yaml
    fps: 20.0                      # feedback frame rate
    interaction_distance: 0.5      # m: enter Interaction this close to the stand location ...
    interaction_facing_deg: 45.0   # ... and facing within this many degrees
    arrival_leave_distance: 1.0    # m: once that close, stay arrived (turn to the action's facing, close in) until this far
    waypoint_min_distance: 0.5     # m: steer to the first waypoint this far past the closest path point
    turn_in_place_deg: 45.0        # turn in place when the waypoint is off by more than this
    turn_resume_deg: 20.0          # ... and once turning, until it is off by less than this
    turn_step_deg: 90.0            # a turn in place is commanded at most this far ahead, the same way round
    walk_speed: 1.0                # m/s far from the waypoint
    slow_down_distance: 1.2        # m: full speed beyond this distance to the waypoint
    stop_distance: 0.2             # m: speed has fallen linearly to 0 here
    speed_control: true            # false: send no speed target ("no speed control" ablation)
    turn_caption: "A person is slowly turning around in place."
    walk_caption: "A person is walking."
    idle_caption: "A person is standing still."
    approach_distance: 0.3         # m: non-distal actions close in to this distance of the object
    seat_approach_distance: 0.1    # m: ... those with a pelvis target (sitting, lying) to this distance
    start_position_error: 0.2      # m: ... and start executing under this position error
    approach_pelvis_target: true   # closing in also sends a pelvis target there, which the IK root refinement follows
    turn_pelvis_target: true       # turning in place also sends a pelvis target over the turn's spot
    reach_pelvis_hold: true        # an executing touch or lift holds the pelvis where the body closed in (the IK still bends and crouches for the hand)
    force_approach_offset: 0.15    # m: force contacts first aim this far out from the surface point (an arm sent straight at a shelf rose into the board below)
    force_retarget_distance: 0.1   # m: force contacts retarget from the surface to a point pressed into the object ...
    force_press_depth: 0.0         # m: ... this far past the surface towards the centre (never past it; at the centre, hands pushed cups off)
    completion_check_frames: 60    # completion is checked after this many executed frames
    completion_hold_frames: 30     # ... and done once it held this many frames in a row (distal: at once); 1: the paper
    contact_target_distance: 0.25  # m: contact done within this of the target ...
    contact_surface_distance: 0.1  # m: ... and this of the object's surface ...
    contact_min_force: 1.0         # N: ... with at least this force on the joint
    non_contact_distance: 0.1      # m: non-contact done within this of the target
    distal_frames: 120             # distal done after executing this many frames
    manipulation_move_distance: 0.1  # m: manipulation done when the object moved this far ...
    manipulation_hand_distance: 0.1  # m: ... while this close to a hand
    lift_squeeze: 0.05             # m: a two-hand lift's hands aim this far past the object's sides until both press on it ...
    lift_raise_height: 0.6         # m: ... then their targets rise this far from the grip (0.4 left 10 kg plants 0.1-0.23 m up, under the 0.25 m) ...
    lift_raise_frames: 40          # ... over this many frames; the lift is done only after them
    action_timeout_frames: 1200    # an action not done this long after it arrived failed
    target_drop_limit: 0.15        # m: a touch, reach or sit failed once its object dropped this far (knocked off its support)
    replan_interval_frames: 20     # replan the path at least this often while navigating
    replan_goal_shift: 0.1         # m: replan at once when the goal moves this far
    replan_keep_margin: 0.5        # m: a replanned path replaces the followed one only when this much shorter from the agent
    new_command_distance: 0.2      # m: a new command (the executor generates at once) when a target moved this far ...
    new_command_facing_deg: 10.0   # ... or the facing turned this much ...
    new_command_speed: 0.2         # ... or the speed changed this much (m/s), or the caption, signals or joints did
