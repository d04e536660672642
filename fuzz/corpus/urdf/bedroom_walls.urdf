<robot name="walls">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual name="wall1">
      <origin xyz="2.8225067 0.0000000028840577 1.4" rpy="0 0 1.5707964"/>
      <geometry>
        <box size="8.466776 0.1 2.8"/>
      </geometry>
    </visual>
    <visual name="wall2">
      <origin xyz="1.268659 4.183388 1.4" rpy="0 0 3.1415927"/>
      <geometry>
        <box size="3.207695 0.1 2.8"/>
      </geometry>
    </visual>
    <visual name="wall3">
      <origin xyz="-0.28518838 2.350729 1.4" rpy="0 0 -1.5707963"/>
      <geometry>
        <box size="3.7653182 0.1 2.8"/>
      </geometry>
    </visual>
    <visual name="wall4">
      <origin xyz="-1.5038476 0.6180697 1.4" rpy="0 0 -3.1415925"/>
      <geometry>
        <box size="2.7373188 0.1 2.8"/>
      </geometry>
    </visual>
    <visual name="wall5">
      <origin xyz="-2.822507 -1.7826595 1.4" rpy="0 0 -1.5707964"/>
      <geometry>
        <box size="4.901458 0.1 2.8"/>
      </geometry>
    </visual>
    <visual name="wall6">
      <origin xyz="0.000000004299693 -4.1833887 1.4" rpy="0 0 0.00000008599386"/>
      <geometry>
        <box size="5.7450137 0.1 2.8"/>
      </geometry>
    </visual>
    <collision name="wall1">
      <origin xyz="2.8225067 0.0000000028840577 1.4" rpy="0 0 1.5707964"/>
      <geometry>
        <box size="8.466776 0.1 2.8"/>
      </geometry>
    </collision>
    <collision name="wall2">
      <origin xyz="1.268659 4.183388 1.4" rpy="0 0 3.1415927"/>
      <geometry>
        <box size="3.207695 0.1 2.8"/>
      </geometry>
    </collision>
    <collision name="wall3">
      <origin xyz="-0.28518838 2.350729 1.4" rpy="0 0 -1.5707963"/>
      <geometry>
        <box size="3.7653182 0.1 2.8"/>
      </geometry>
    </collision>
    <collision name="wall4">
      <origin xyz="-1.5038476 0.6180697 1.4" rpy="0 0 -3.1415925"/>
      <geometry>
        <box size="2.7373188 0.1 2.8"/>
      </geometry>
    </collision>
    <collision name="wall5">
      <origin xyz="-2.822507 -1.7826595 1.4" rpy="0 0 -1.5707964"/>
      <geometry>
        <box size="4.901458 0.1 2.8"/>
      </geometry>
    </collision>
    <collision name="wall6">
      <origin xyz="0.000000004299693 -4.1833887 1.4" rpy="0 0 0.00000008599386"/>
      <geometry>
        <box size="5.7450137 0.1 2.8"/>
      </geometry>
    </collision>
  </link>
</robot>