cmake_minimum_required(VERSION 3.8)
project(bibo_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/JointTarget.msg"
  "msg/ActionCommand.msg"
  "msg/ExecutorCommand.msg"
  "msg/MotionChunk.msg"
  "msg/Contact.msg"
  "msg/ObjectPose.msg"
  "msg/SimFeedback.msg"
  "msg/BoxPart.msg"
  "msg/SceneObject.msg"
  "msg/SceneDescription.msg"
  "msg/ActionStatus.msg"
  "msg/AgentStatus.msg"
  "srv/PlanPath.srv"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
