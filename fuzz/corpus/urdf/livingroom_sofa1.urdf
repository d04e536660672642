<robot name="sofa1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="left armrest">
      <origin xyz="0 0.8669754 0.3187597" rpy="0 0 0"/>
      <geometry>
        <box size="0.82309353 0.15189499 0.6375194"/>
      </geometry>
    </visual>
    <visual name="right armrest">
      <origin xyz="0 -0.8669754 0.3187597" rpy="0 0 0"/>
      <geometry>
        <box size="0.82309353 0.15189499 0.6375194"/>
      </geometry>
    </visual>
    <visual name="backrest">
      <origin xyz="-0.3099752 0 0.47125843" rpy="0 0 0"/>
      <geometry>
        <box size="0.20314315 1.5820559 0.94251686"/>
      </geometry>
    </visual>
    <visual name="seat">
      <origin xyz="0.101571575 0 0.2098948" rpy="0 0 0"/>
      <geometry>
        <box size="0.6199504 1.5820559 0.4197896"/>
      </geometry>
    </visual>
    <collision name="left armrest">
      <origin xyz="0 0.8669754 0.3187597" rpy="0 0 0"/>
      <geometry>
        <box size="0.82309353 0.15189499 0.6375194"/>
      </geometry>
    </collision>
    <collision name="right armrest">
      <origin xyz="0 -0.8669754 0.3187597" rpy="0 0 0"/>
      <geometry>
        <box size="0.82309353 0.15189499 0.6375194"/>
      </geometry>
    </collision>
    <collision name="backrest">
      <origin xyz="-0.3099752 0 0.47125843" rpy="0 0 0"/>
      <geometry>
        <box size="0.20314315 1.5820559 0.94251686"/>
      </geometry>
    </collision>
    <collision name="seat">
      <origin xyz="0.101571575 0 0.2098948" rpy="0 0 0"/>
      <geometry>
        <box size="0.6199504 1.5820559 0.4197896"/>
      </geometry>
    </collision>
  </link>
</robot>