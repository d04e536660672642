# Parameters of the sim_bridge node (rapier simulator), ROS 2 params format.
sim_bridge:
  ros__parameters:
    scene_dir: ""              # scene directory with scene.json (bibo scene gen --out DIR); required
    start_seed: 0              # seed of the start point on the walkable floor and the facing
    start_padding: 0.3         # metres the start point keeps from walls and objects
    mode: lockstep             # lockstep: step only as far as reference frames arrived; realtime: 20 fps wall clock
    substeps: 6                # physics steps per 20 fps frame (120 Hz)
    solver_iterations: 1       # solver iterations per physics step
    friction: 0.9              # friction coefficient of every collider
    dynamic_density: 50.0      # kg/m3 of dynamic (small) objects
    grasp: true                # two-hand grasp constraint: fixed joints hold an object both hands are sent to and touch from opposing sides; false: friction alone
    root_assist_push_limit: 0.5 # body weights the root assist may push the pelvis sideways or down at most (.inf: no limit; unlimited, it pressed seated bodies into seats with 1.4 body weights and heads into lamp shades, docs/results.md); holding it up is not limited
    root_assist: 1.0           # scale of the root assist's gains (the spring pulling the pelvis to the reference root): 1 as tuned, 0 off; its force is on /sim/root_assist
    fall_height_drop: 0.3      # fallen: pelvis this many metres below the reference's
    fall_extra_tilt: 0.8       # fallen: torso tilted this many radians more than the reference's
    answer_timeout: 5.0        # lockstep: seconds to wait for the executor's answer to a frame before stepping on
