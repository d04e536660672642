# The backbone demo: one relay node that acknowledges every /instruction on /agent_status
# and /status_text. `bibo launch launch_yaml/demo.launch.yaml`, then publish an instruction.
launch:
- arg:
    name: prefix
    default: "received instruction:"
- node:
    pkg: bibo
    exec: relay
    name: relay
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(dirname)/../config/demo.yaml"
    - name: prefix
      value: "$(var prefix)"
