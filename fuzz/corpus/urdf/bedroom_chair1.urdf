<robot name="chair1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="leg1">
      <origin xyz="0.21468411 0.21468411 0.19405362" rpy="0 0 0"/>
      <geometry>
        <box size="0.03999999 0.03999999 0.38810724"/>
      </geometry>
    </visual>
    <visual name="leg2">
      <origin xyz="-0.21468411 0.21468411 0.19405362" rpy="0 0 0"/>
      <geometry>
        <box size="0.03999999 0.03999999 0.38810724"/>
      </geometry>
    </visual>
    <visual name="leg3">
      <origin xyz="-0.21468411 -0.21468411 0.19405362" rpy="0 0 0"/>
      <geometry>
        <box size="0.03999999 0.03999999 0.38810724"/>
      </geometry>
    </visual>
    <visual name="leg4">
      <origin xyz="0.21468411 -0.21468411 0.19405362" rpy="0 0 0"/>
      <geometry>
        <box size="0.03999999 0.03999999 0.38810724"/>
      </geometry>
    </visual>
    <visual name="seat">
      <origin xyz="0 0 0.41310725" rpy="0 0 0"/>
      <geometry>
        <box size="0.46936822 0.46936822 0.050000012"/>
      </geometry>
    </visual>
    <visual name="backrest">
      <origin xyz="-0.2096841 0 0.63330644" rpy="0 0 0"/>
      <geometry>
        <box size="0.049999997 0.46936822 0.39039838"/>
      </geometry>
    </visual>
    <collision name="leg1">
      <origin xyz="0.21468411 0.21468411 0.19405362" rpy="0 0 0"/>
      <geometry>
        <box size="0.03999999 0.03999999 0.38810724"/>
      </geometry>
    </collision>
    <collision name="leg2">
      <origin xyz="-0.21468411 0.21468411 0.19405362" rpy="0 0 0"/>
      <geometry>
        <box size="0.03999999 0.03999999 0.38810724"/>
      </geometry>
    </collision>
    <collision name="leg3">
      <origin xyz="-0.21468411 -0.21468411 0.19405362" rpy="0 0 0"/>
      <geometry>
        <box size="0.03999999 0.03999999 0.38810724"/>
      </geometry>
    </collision>
    <collision name="leg4">
      <origin xyz="0.21468411 -0.21468411 0.19405362" rpy="0 0 0"/>
      <geometry>
        <box size="0.03999999 0.03999999 0.38810724"/>
      </geometry>
    </collision>
    <collision name="seat">
      <origin xyz="0 0 0.41310725" rpy="0 0 0"/>
      <geometry>
        <box size="0.46936822 0.46936822 0.050000012"/>
      </geometry>
    </collision>
    <collision name="backrest">
      <origin xyz="-0.2096841 0 0.63330644" rpy="0 0 0"/>
      <geometry>
        <box size="0.049999997 0.46936822 0.39039838"/>
      </geometry>
    </collision>
  </link>
</robot>