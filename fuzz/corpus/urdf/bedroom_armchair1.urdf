<robot name="armchair1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="left armrest">
      <origin xyz="0 0.38166568 0.3014901" rpy="0 0 0"/>
      <geometry>
        <box size="0.9683438 0.17780143 0.6029802"/>
      </geometry>
    </visual>
    <visual name="right armrest">
      <origin xyz="0 -0.38166568 0.3014901" rpy="0 0 0"/>
      <geometry>
        <box size="0.9683438 0.17780143 0.6029802"/>
      </geometry>
    </visual>
    <visual name="backrest">
      <origin xyz="-0.39339346 0 0.46639997" rpy="0 0 0"/>
      <geometry>
        <box size="0.18155691 0.5855299 0.93279994"/>
      </geometry>
    </visual>
    <visual name="seat">
      <origin xyz="0.090778455 0 0.23520091" rpy="0 0 0"/>
      <geometry>
        <box size="0.7867869 0.5855299 0.47040182"/>
      </geometry>
    </visual>
    <collision name="left armrest">
      <origin xyz="0 0.38166568 0.3014901" rpy="0 0 0"/>
      <geometry>
        <box size="0.9683438 0.17780143 0.6029802"/>
      </geometry>
    </collision>
    <collision name="right armrest">
      <origin xyz="0 -0.38166568 0.3014901" rpy="0 0 0"/>
      <geometry>
        <box size="0.9683438 0.17780143 0.6029802"/>
      </geometry>
    </collision>
    <collision name="backrest">
      <origin xyz="-0.39339346 0 0.46639997" rpy="0 0 0"/>
      <geometry>
        <box size="0.18155691 0.5855299 0.93279994"/>
      </geometry>
    </collision>
    <collision name="seat">
      <origin xyz="0.090778455 0 0.23520091" rpy="0 0 0"/>
      <geometry>
        <box size="0.7867869 0.5855299 0.47040182"/>
      </geometry>
    </collision>
  </link>
</robot>