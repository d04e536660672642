<robot name="tv1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="base">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry>
        <box size="0.32 0.48 0.02"/>
      </geometry>
    </visual>
    <visual name="neck">
      <origin xyz="-0.01 0 0.078403085" rpy="0 0 0"/>
      <geometry>
        <box size="0.04 0.06 0.11680618"/>
      </geometry>
    </visual>
    <visual name="screen">
      <origin xyz="0 0 0.5474529" rpy="0 0 0"/>
      <geometry>
        <box size="0.05 1.4600773 0.8212935"/>
      </geometry>
    </visual>
    <collision name="base">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry>
        <box size="0.32 0.48 0.02"/>
      </geometry>
    </collision>
    <collision name="neck">
      <origin xyz="-0.01 0 0.078403085" rpy="0 0 0"/>
      <geometry>
        <box size="0.04 0.06 0.11680618"/>
      </geometry>
    </collision>
    <collision name="screen">
      <origin xyz="0 0 0.5474529" rpy="0 0 0"/>
      <geometry>
        <box size="0.05 1.4600773 0.8212935"/>
      </geometry>
    </collision>
  </link>
</robot>