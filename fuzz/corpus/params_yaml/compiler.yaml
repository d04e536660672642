# Parameters of the instruction compiler node (paper 3.2, C.1-C.2), ROS 2 params format.
compiler:
  ros__parameters:
    backend: offline               # offline (rule-based planner) or vlm
    vlm_config: config/vlm.yaml    # backend vlm: the endpoint (or pass config/vlm.yaml as a params file)
    vlm_url: ""                    # backend vlm: base URL override, e.g. http://127.0.0.1:11434/v1
    vlm_model: ""                  # backend vlm: model override
    scene_dir: ""                  # scene directory (scene.json); set per run
    navigator_params: config/navigator.yaml   # obstacle map: which stand points are free
    output_dir: ""                 # each planning step saved here (plan.json, prompts, images); empty: not saved
    max_instruction_bytes: 10000   # longer instructions are refused with a failed status (refined ones too)
    max_dump_bytes: 50000000       # most bytes of planning steps saved under output_dir per run
    instances: 5                   # attribute-analysis instances voted over
    replan_frames: 150             # plan again after this many frames without another trigger
    max_rounds: 6                  # most next-action rounds per planning step
    format_retries: 2              # most re-asks of a stage after a format violation
    max_reflections: 3             # most rollbacks with a reflection note per instruction
    fps: 20.0                      # simulation frame rate
    image_labels: true             # false: stand pose and key-joint points asked as coordinates (ablation)
