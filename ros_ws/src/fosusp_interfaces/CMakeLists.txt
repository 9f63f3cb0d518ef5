cmake_minimum_required(VERSION 3.16)
project(fosusp_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ActuatorCommand.msg"
  "msg/DaqSamples.msg"
  "msg/CircuitState.msg"
  "msg/RigStatus.msg"
  "msg/PortSamples.msg"
  "msg/RunSummary.msg"
  "srv/StartRun.srv"
  "srv/StopRun.srv"
  "srv/EStop.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
