<robot name="cup1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 -0.010686272 0.04155782" rpy="0 0 0"/>
      <mass value="0.031802755"/>
      <inertia ixx="0.000039989518" ixy="0" ixz="0" iyy="0.000036872214" iyz="0.000000000000000000067762636" izz="0.000041142208"/>
    </inertial>
    <visual name="body">
      <origin xyz="0 -0.012499999 0.041557815" rpy="0 0 0"/>
      <geometry>
        <box size="0.08603868 0.08603868 0.08311563"/>
      </geometry>
    </visual>
    <visual name="handle">
      <origin xyz="0 0.04301934 0.041557815" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.024999999 0.04155781"/>
      </geometry>
    </visual>
    <collision name="body">
      <origin xyz="0 -0.012499999 0.041557815" rpy="0 0 0"/>
      <geometry>
        <box size="0.08603868 0.08603868 0.08311563"/>
      </geometry>
    </collision>
    <collision name="handle">
      <origin xyz="0 0.04301934 0.041557815" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.024999999 0.04155781"/>
      </geometry>
    </collision>
  </link>
</robot>