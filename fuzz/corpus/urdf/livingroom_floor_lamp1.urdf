<robot name="floor lamp1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="base">
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry>
        <box size="0.31030202 0.31030202 0.03"/>
      </geometry>
    </visual>
    <visual name="pole">
      <origin xyz="0 0 0.5689477" rpy="0 0 0"/>
      <geometry>
        <box size="0.03723624 0.03723624 1.0778954"/>
      </geometry>
    </visual>
    <visual name="shade">
      <origin xyz="0 0 1.2410588" rpy="0 0 0"/>
      <geometry>
        <box size="0.38046685 0.38046685 0.26632679"/>
      </geometry>
    </visual>
    <collision name="base">
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry>
        <box size="0.31030202 0.31030202 0.03"/>
      </geometry>
    </collision>
    <collision name="pole">
      <origin xyz="0 0 0.5689477" rpy="0 0 0"/>
      <geometry>
        <box size="0.03723624 0.03723624 1.0778954"/>
      </geometry>
    </collision>
    <collision name="shade">
      <origin xyz="0 0 1.2410588" rpy="0 0 0"/>
      <geometry>
        <box size="0.38046685 0.38046685 0.26632679"/>
      </geometry>
    </collision>
  </link>
</robot>