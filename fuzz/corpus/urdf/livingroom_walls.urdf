<robot name="walls">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="wall1">
      <origin xyz="0 -4.2472935 1.4" rpy="0 0 0"/>
      <geometry>
        <box size="9.378102 0.1 2.8"/>
      </geometry>
    </visual>
    <visual name="wall2">
      <origin xyz="4.6390514 0 1.4" rpy="0 0 1.5707964"/>
      <geometry>
        <box size="8.594586 0.1 2.8"/>
      </geometry>
    </visual>
    <visual name="wall3">
      <origin xyz="0 4.2472935 1.4" rpy="0 0 3.1415927"/>
      <geometry>
        <box size="9.378102 0.1 2.8"/>
      </geometry>
    </visual>
    <visual name="wall4">
      <origin xyz="-4.6390514 0 1.4" rpy="0 0 -1.5707964"/>
      <geometry>
        <box size="8.594586 0.1 2.8"/>
      </geometry>
    </visual>
    <collision name="wall1">
      <origin xyz="0 -4.2472935 1.4" rpy="0 0 0"/>
      <geometry>
        <box size="9.378102 0.1 2.8"/>
      </geometry>
    </collision>
    <collision name="wall2">
      <origin xyz="4.6390514 0 1.4" rpy="0 0 1.5707964"/>
      <geometry>
        <box size="8.594586 0.1 2.8"/>
      </geometry>
    </collision>
    <collision name="wall3">
      <origin xyz="0 4.2472935 1.4" rpy="0 0 3.1415927"/>
      <geometry>
        <box size="9.378102 0.1 2.8"/>
      </geometry>
    </collision>
    <collision name="wall4">
      <origin xyz="-4.6390514 0 1.4" rpy="0 0 -1.5707964"/>
      <geometry>
        <box size="8.594586 0.1 2.8"/>
      </geometry>
    </collision>
  </link>
</robot>