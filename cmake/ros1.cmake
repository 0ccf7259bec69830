# ROS 1 as Debian 12 ships it (librosbag-storage-dev, libroscpp-dev, ...). Its catkin/ament CMake
# configs and pkg-config files do not resolve outside a ROS workspace (pluginlib.pc is missing,
# pluginlib's config needs python3-ament-package on the interpreter CMake finds), so headers and
# libraries are found directly. ROS 1's generated message headers do not compile as C++20
# (std::allocator<void>::rebind): code that includes them is built as C++17.

# Debian puts the headers pluginlib (bag.h includes it) needs one folder deeper than /usr/include.
set(DARKSLAM_ROS1_INCLUDE_DIRS /usr/include/pluginlib /usr/include/class_loader /usr/include/rcpputils
                               /usr/include/rcutils /usr/include/ament_index_cpp)

# darkslam_find_ros1_libraries(VAR lib...): VAR_LIBRARIES, VAR_FOUND (all found), VAR_MISSING.
function(darkslam_find_ros1_libraries var)
  set(libs "")
  set(missing "")
  foreach(name IN LISTS ARGN)
    find_library(DARKSLAM_ROS1_LIB_${name} ${name})
    if(DARKSLAM_ROS1_LIB_${name})
      list(APPEND libs "${DARKSLAM_ROS1_LIB_${name}}")
    else()
      list(APPEND missing "lib${name}")
    endif()
  endforeach()
  set(${var}_LIBRARIES "${libs}" PARENT_SCOPE)
  set(${var}_MISSING "${missing}" PARENT_SCOPE)
  if(missing)
    set(${var}_FOUND FALSE PARENT_SCOPE)
  else()
    set(${var}_FOUND TRUE PARENT_SCOPE)
  endif()
endfunction()

# darkslam_find_ros1_headers(VAR header...): VAR_FOUND, VAR_MISSING.
function(darkslam_find_ros1_headers var)
  set(missing "")
  foreach(header IN LISTS ARGN)
    string(MAKE_C_IDENTIFIER "${header}" id)
    find_path(DARKSLAM_ROS1_INC_${id} ${header} PATHS ${DARKSLAM_ROS1_INCLUDE_DIRS})
    if(NOT DARKSLAM_ROS1_INC_${id})
      list(APPEND missing "${header}")
    endif()
  endforeach()
  set(${var}_MISSING "${missing}" PARENT_SCOPE)
  if(missing)
    set(${var}_FOUND FALSE PARENT_SCOPE)
  else()
    set(${var}_FOUND TRUE PARENT_SCOPE)
  endif()
endfunction()

# The bag reader and writer (src/io/bag_*.cpp): rosbag_storage and the message headers.
# Defines the target darkslam_ros1_bag when found.
function(darkslam_find_rosbag)
  darkslam_find_ros1_libraries(BAG rosbag_storage rostime roscpp_serialization cpp_common console_bridge)
  darkslam_find_ros1_headers(BAG_H rosbag/bag.h pluginlib/class_loader.hpp class_loader/class_loader.hpp
                             rcpputils/shared_library.hpp sensor_msgs/Image.h sensor_msgs/CompressedImage.h geometry_msgs/PoseStamped.h
                             tf2_msgs/TFMessage.h)
  if(NOT BAG_FOUND OR NOT BAG_H_FOUND)
    message(STATUS "ROS 1 bags: not supported (missing ${BAG_MISSING} ${BAG_H_MISSING}; scripts/install-deps "
                   "installs librosbag-storage-dev and the message packages)")
    return()
  endif()
  add_library(darkslam_ros1_bag INTERFACE)
  target_include_directories(darkslam_ros1_bag SYSTEM INTERFACE ${DARKSLAM_ROS1_INCLUDE_DIRS})
  target_link_libraries(darkslam_ros1_bag INTERFACE ${BAG_LIBRARIES})
  message(STATUS "ROS 1 bags: supported (rosbag_storage)")
endfunction()

# The node (ros/): roscpp, cv_bridge, image_transport, tf2_ros and the message headers. Defines
# the target darkslam_ros1_node_deps when found.
function(darkslam_find_roscpp)
  darkslam_find_ros1_libraries(NODE roscpp rosconsole rostime roscpp_serialization cpp_common xmlrpcpp cv_bridge
                               image_transport tf2_ros tf2 message_filters actionlib)
  darkslam_find_ros1_headers(NODE_H ros/ros.h cv_bridge/cv_bridge.h image_transport/image_transport.h
                             tf2_ros/transform_broadcaster.h sensor_msgs/PointCloud2.h nav_msgs/Path.h
                             geometry_msgs/PoseStamped.h std_msgs/String.h)
  if(NOT NODE_FOUND OR NOT NODE_H_FOUND)
    message(STATUS "ROS 1 node: not built (missing ${NODE_MISSING} ${NODE_H_MISSING}; scripts/install-deps --ros "
                   "installs them)")
    return()
  endif()
  find_package(Boost REQUIRED COMPONENTS system thread)
  add_library(darkslam_ros1_node_deps INTERFACE)
  target_include_directories(darkslam_ros1_node_deps SYSTEM INTERFACE ${DARKSLAM_ROS1_INCLUDE_DIRS})
  target_link_libraries(darkslam_ros1_node_deps INTERFACE ${NODE_LIBRARIES} Boost::system Boost::thread)
  message(STATUS "ROS 1 node: building darkslam_ros (ros/)")
endfunction()
