# The IK node (paper D.5): FABRIK on shoulder-elbow-wrist towards the wrist targets.
ik:
  ros__parameters:
    enabled: true           # false: pass chunks through unrefined ("no IK" ablation)
    max_iterations: 50      # iteration cap
    tolerance: 0.001        # metres, wrist to target
    hand_offset: 0.08       # metres, hand beyond the wrist along the forearm
    blend_frames: 6         # frames to blend IK in or out (0.3 s at 20 fps)
    pelvis_max_shift: 0.6   # metres a chunk may be moved on the floor to end its pelvis on the pelvis target (0: off)
    pelvis_max_rise: 0.0    # metres a chunk's pelvis may end above a lower pelvis target (a seat) before its upper body is lowered onto it
    max_bend_deg: 40        # degrees a standing body may bend forward at the hips towards a wrist target below its reach (0: none, the paper)
    max_crouch: 0.30        # metres the pelvis may then crouch under the standing height (knees bent) to reach it (0: none, the paper)
    lie_frames: 60          # frames to carry a seated body with a pelvis and a head target on a bed to lying on its back (0: off, the paper)
    swivel_frames: 40       # frames to turn a body seated from beside its seat towards its knee targets (0: off, the paper)
    hand_speed: 1.0         # m/s the point an arm whose hand presses on its target is solved towards may move towards it (0: no limit, the paper) ...
    hand_contact_speed: 0.2 # m/s ... within hand_contact_distance of it (a cup struck at 2 m/s flew off its table)
    hand_contact_distance: 0.15  # metres
    force_targets_hand: true  # a target the hand presses on is for the hand (hand_offset past the wrist), not the wrist (false: the paper)
