<robot name="wall painting1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="frame">
      <origin xyz="-0.0025 0 0.42500794" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 1.04191 0.8500159"/>
      </geometry>
    </visual>
    <visual name="canvas">
      <origin xyz="0.015000001 0 0.42500794" rpy="0 0 0"/>
      <geometry>
        <box size="0.005 0.96191007 0.77001584"/>
      </geometry>
    </visual>
    <collision name="frame">
      <origin xyz="-0.0025 0 0.42500794" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 1.04191 0.8500159"/>
      </geometry>
    </collision>
    <collision name="canvas">
      <origin xyz="0.015000001 0 0.42500794" rpy="0 0 0"/>
      <geometry>
        <box size="0.005 0.96191007 0.77001584"/>
      </geometry>
    </collision>
  </link>
</robot>