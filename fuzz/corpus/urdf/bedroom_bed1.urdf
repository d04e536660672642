<robot name="bed1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="headboard">
      <origin xyz="-1.0323316 0 0.48889136" rpy="0 0 0"/>
      <geometry>
        <box size="0.07999998 1.6 0.9777827"/>
      </geometry>
    </visual>
    <visual name="frame">
      <origin xyz="0.03999999 0 0.118761994" rpy="0 0 0"/>
      <geometry>
        <box size="2.0646632 1.6 0.23752399"/>
      </geometry>
    </visual>
    <visual name="mattress">
      <origin xyz="0.03999999 0 0.3474277" rpy="0 0 0"/>
      <geometry>
        <box size="2.0646632 1.6 0.21980743"/>
      </geometry>
    </visual>
    <visual name="left pillow">
      <origin xyz="-0.74233156 0.38500002 0.5173314" rpy="0 0 0"/>
      <geometry>
        <box size="0.39999998 0.67 0.120000005"/>
      </geometry>
    </visual>
    <visual name="right pillow">
      <origin xyz="-0.74233156 -0.38500002 0.5173314" rpy="0 0 0"/>
      <geometry>
        <box size="0.39999998 0.67 0.120000005"/>
      </geometry>
    </visual>
    <collision name="headboard">
      <origin xyz="-1.0323316 0 0.48889136" rpy="0 0 0"/>
      <geometry>
        <box size="0.07999998 1.6 0.9777827"/>
      </geometry>
    </collision>
    <collision name="frame">
      <origin xyz="0.03999999 0 0.118761994" rpy="0 0 0"/>
      <geometry>
        <box size="2.0646632 1.6 0.23752399"/>
      </geometry>
    </collision>
    <collision name="mattress">
      <origin xyz="0.03999999 0 0.3474277" rpy="0 0 0"/>
      <geometry>
        <box size="2.0646632 1.6 0.21980743"/>
      </geometry>
    </collision>
    <collision name="left pillow">
      <origin xyz="-0.74233156 0.38500002 0.5173314" rpy="0 0 0"/>
      <geometry>
        <box size="0.39999998 0.67 0.120000005"/>
      </geometry>
    </collision>
    <collision name="right pillow">
      <origin xyz="-0.74233156 -0.38500002 0.5173314" rpy="0 0 0"/>
      <geometry>
        <box size="0.39999998 0.67 0.120000005"/>
      </geometry>
    </collision>
  </link>
</robot>