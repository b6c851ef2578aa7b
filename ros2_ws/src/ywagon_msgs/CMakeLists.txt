cmake_minimum_required(VERSION 3.8)
project(ywagon_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/CommandHorizon.msg"
  "msg/CurrentReference.msg"
  "msg/EncoderSample.msg"
  "msg/FaultCommand.msg"
  "msg/MoveCommand.msg"
  "msg/PlantTruth.msg"
  "msg/PlantTruthBatch.msg"
  "msg/ServoState.msg"
  "msg/ServoStateBatch.msg"
  "msg/ServoStatus.msg"
  DEPENDENCIES builtin_interfaces std_msgs
)

# The ROS 2 wheels on PyPI export imported targets whose include directories
# point at the Python and NumPy headers of the machine that built the wheels
# (/opt/python/cp311-cp311/...).  CMake's generate step rejects missing include
# directories, so point every such target at this interpreter's headers.  On a
# regular ROS 2 installation no target matches and nothing changes.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
get_directory_property(_ywagon_imported_targets IMPORTED_TARGETS)
foreach(_target IN LISTS _ywagon_imported_targets)
  get_target_property(_include_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(_include_dirs AND _include_dirs MATCHES "/opt/python/cp[0-9]+-cp[0-9]+/")
    set_target_properties(${_target} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
