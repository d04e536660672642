<robot name="book stack1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.046563387" rpy="0 0 0"/>
      <mass value="0.17719595"/>
      <inertia ixx="0.00068797125" ixy="0" ixz="0" iyy="0.00068276736" iyz="0" izz="0.0011121526"/>
    </inertial>
    <visual name="book1">
      <origin xyz="0 0 0.021753598" rpy="0 0 0"/>
      <geometry>
        <box size="0.19566728 0.19485588 0.043507196"/>
      </geometry>
    </visual>
    <visual name="book2">
      <origin xyz="0 0 0.05489552" rpy="0 0 0"/>
      <geometry>
        <box size="0.19390064 0.19950223 0.022776648"/>
      </geometry>
    </visual>
    <visual name="book3">
      <origin xyz="0 0 0.080240384" rpy="0 0 0"/>
      <geometry>
        <box size="0.18987776 0.18943906 0.027913071"/>
      </geometry>
    </visual>
    <collision name="book1">
      <origin xyz="0 0 0.021753598" rpy="0 0 0"/>
      <geometry>
        <box size="0.19566728 0.19485588 0.043507196"/>
      </geometry>
    </collision>
    <collision name="book2">
      <origin xyz="0 0 0.05489552" rpy="0 0 0"/>
      <geometry>
        <box size="0.19390064 0.19950223 0.022776648"/>
      </geometry>
    </collision>
    <collision name="book3">
      <origin xyz="0 0 0.080240384" rpy="0 0 0"/>
      <geometry>
        <box size="0.18987776 0.18943906 0.027913071"/>
      </geometry>
    </collision>
  </link>
</robot>