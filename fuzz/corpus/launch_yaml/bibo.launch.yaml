# The whole bibo graph, one process per node, each restarted if it dies:
#   /instruction -> compiler -> state_machine <-> navigator -> executor -> ik -> sim_bridge
#   and /feedback, /agent_status back up.
# `bibo launch launch_yaml/bibo.launch.yaml scene_dir:=runs/scenes/livingroom_0000`, then
# publish an instruction; `bibo run "have a rest"` starts this same file (it puts the
# ground-truth planner in the compiler's place when given --task).
launch:
- arg:
    name: scene_dir
- arg:
    name: mode
    default: lockstep
- arg:
    name: out_dir
    default: runs/launch
- node:
    pkg: bibo
    exec: sim_bridge
    name: sim_bridge
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(dirname)/../config/sim_bridge.yaml"
    - name: scene_dir
      value: "$(var scene_dir)"
    - name: mode
      value: "$(var mode)"
- node:
    pkg: bibo
    exec: navigator
    name: navigator
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(dirname)/../config/navigator.yaml"
    - name: scene_dir
      value: "$(var scene_dir)"
- node:
    pkg: bibo
    exec: state_machine
    name: state_machine
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(dirname)/../config/state_machine.yaml"
    - name: scene_dir
      value: "$(var scene_dir)"
    - name: navigator_params
      value: "$(dirname)/../config/navigator.yaml"
- node:
    pkg: bibo
    exec: ik
    name: ik
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(dirname)/../config/ik.yaml"
- node:
    pkg: bibo
    exec: executor
    name: executor
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(dirname)/../config/executor.yaml"
- node:
    pkg: bibo
    exec: compiler
    name: compiler
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(dirname)/../config/compiler.yaml"
    - name: scene_dir
      value: "$(var scene_dir)"
    - name: output_dir
      value: "$(var out_dir)/planner"
