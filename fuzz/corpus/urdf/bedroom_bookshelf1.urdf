<robot name="bookshelf1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="back">
      <origin xyz="-0.16269109 0 0.6065206" rpy="0 0 0"/>
      <geometry>
        <box size="0.019999996 1.0650923 1.2130412"/>
      </geometry>
    </visual>
    <visual name="left side">
      <origin xyz="0 0.5225462 0.6065206" rpy="0 0 0"/>
      <geometry>
        <box size="0.34538218 0.01999998 1.2130412"/>
      </geometry>
    </visual>
    <visual name="right side">
      <origin xyz="0 -0.5225462 0.6065206" rpy="0 0 0"/>
      <geometry>
        <box size="0.34538218 0.01999998 1.2130412"/>
      </geometry>
    </visual>
    <visual name="board1">
      <origin xyz="0.009999998 0 0.01" rpy="0 0 0"/>
      <geometry>
        <box size="0.32538217 1.0250924 0.02"/>
      </geometry>
    </visual>
    <visual name="board2">
      <origin xyz="0.009999998 0 0.4076804" rpy="0 0 0"/>
      <geometry>
        <box size="0.32538217 1.0250924 0.02000001"/>
      </geometry>
    </visual>
    <visual name="board3">
      <origin xyz="0.009999998 0 0.8053608" rpy="0 0 0"/>
      <geometry>
        <box size="0.32538217 1.0250924 0.01999998"/>
      </geometry>
    </visual>
    <visual name="board4">
      <origin xyz="0.009999998 0 1.2030412" rpy="0 0 0"/>
      <geometry>
        <box size="0.32538217 1.0250924 0.01999998"/>
      </geometry>
    </visual>
    <collision name="back">
      <origin xyz="-0.16269109 0 0.6065206" rpy="0 0 0"/>
      <geometry>
        <box size="0.019999996 1.0650923 1.2130412"/>
      </geometry>
    </collision>
    <collision name="left side">
      <origin xyz="0 0.5225462 0.6065206" rpy="0 0 0"/>
      <geometry>
        <box size="0.34538218 0.01999998 1.2130412"/>
      </geometry>
    </collision>
    <collision name="right side">
      <origin xyz="0 -0.5225462 0.6065206" rpy="0 0 0"/>
      <geometry>
        <box size="0.34538218 0.01999998 1.2130412"/>
      </geometry>
    </collision>
    <collision name="board1">
      <origin xyz="0.009999998 0 0.01" rpy="0 0 0"/>
      <geometry>
        <box size="0.32538217 1.0250924 0.02"/>
      </geometry>
    </collision>
    <collision name="board2">
      <origin xyz="0.009999998 0 0.4076804" rpy="0 0 0"/>
      <geometry>
        <box size="0.32538217 1.0250924 0.02000001"/>
      </geometry>
    </collision>
    <collision name="board3">
      <origin xyz="0.009999998 0 0.8053608" rpy="0 0 0"/>
      <geometry>
        <box size="0.32538217 1.0250924 0.01999998"/>
      </geometry>
    </collision>
    <collision name="board4">
      <origin xyz="0.009999998 0 1.2030412" rpy="0 0 0"/>
      <geometry>
        <box size="0.32538217 1.0250924 0.01999998"/>
      </geometry>
    </collision>
  </link>
</robot>