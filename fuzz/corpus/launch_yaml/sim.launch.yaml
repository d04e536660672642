# The simulator on its own: `bibo launch launch_yaml/sim.launch.yaml scene_dir:=scenes/livingroom_0000`
# (generate scenes with `bibo scene gen --out scenes`). mode:=realtime paces it at 20 fps.
launch:
- arg:
    name: scene_dir
- arg:
    name: mode
    default: lockstep
- node:
    pkg: bibo
    exec: sim_bridge
    name: sim_bridge
    param:
    - from: "$(dirname)/../config/sim_bridge.yaml"
    - name: scene_dir
      value: "$(var scene_dir)"
    - name: mode
      value: "$(var mode)"
