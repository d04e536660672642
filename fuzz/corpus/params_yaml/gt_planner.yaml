# Parameters of the ground-truth planner node, ROS 2 params format.
gt_planner:
  ros__parameters:
    scene_dir: ""                  # scene directory; set per run
    task_file: ""                  # the scene's tasks.json, or a JSON file with one task
    task_id: ""                    # task to run at start; empty: wait for /instruction naming one
    navigator_params: config/navigator.yaml
