cmake_minimum_required(VERSION 3.22)
project(heft VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Online identification of robot payload inertial parameters from wrist F/T data")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HEFT_BUILD_TESTS "Build heft's tests" ON)
option(HEFT_BUILD_BENCHMARKS "Build heft's benchmarks" ON)
option(HEFT_BUILD_CLI "Build the heft command-line tool" ON)
option(HEFT_BUILD_PYTHON "Build the heft Python module (pybind11, numpy)" ON)

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)   # Debian 12: 0.7, imported target `yaml-cpp`
find_package(urdfdom REQUIRED)    # imported target urdfdom::urdfdom_model
find_package(NLopt REQUIRED)      # excitation design; imported target NLopt::nlopt
find_package(Threads REQUIRED)    # the thread beside the parse in heft estimate (log_estimation.cpp), heft live
# Compressed chunks of MCAP bags (src/io/mcap_reader.cpp): libzstd-dev, liblz4-dev, through pkg-config.
# Linked by their full paths, so the exported static libheft needs no pkg-config in its consumers.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HEFT_ZSTD REQUIRED libzstd)
pkg_check_modules(HEFT_LZ4 REQUIRED liblz4)
find_package(BZip2 REQUIRED)      # bz2 chunks of ROS 1 bags (src/io/rosbag1_reader.cpp): libbz2-dev

# The library in layers (docs/architecture.md "Layers"): each an object library with its own
# dependencies that may use only the layers below it,
#   core -> io -> robot -> sim -> compliant -> pipeline (pipeline uses sim only through compliant),
# and heft (heft::heft, libheft.a) made of all their objects. Two checks hold the order:
# scripts/check_layers.py refuses an include of a higher layer (run by every build, before heft links,
# and by the test heft_layer_includes), and the test heft_layer_links links each layer with the
# layers below it alone, as a shared library with --no-undefined, so a call upwards fails to link.
#   heft_layer(NAME SOURCES ... [DEPENDS lower layers] [LIBRARIES external targets])
set(HEFT_LAYERS "")
function(heft_layer name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;DEPENDS;LIBRARIES")
  add_library(heft_${name} OBJECT ${arg_SOURCES})
  target_compile_options(heft_${name} PRIVATE -Wall -Wextra -Wpedantic)
  # The per-sample path is many tiny fixed-size Eigen products; at -O2 g++ leaves some of them out of
  # line. -O3 inlines them (robot RNEA ~1.4x faster, measured in bench/bench_robot.cpp).
  target_compile_options(heft_${name} PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O3>)
  # heft never reads errno after a math call; without it g++ may fuse sin and cos into one sincos.
  target_compile_options(heft_${name} PRIVATE -fno-math-errno)
  # Eigen and the standard headers every unit parses, precompiled once per layer (a second less a
  # unit on the 2-core machine). Units compiled at another -O than the layer's, whose functions from
  # the header would keep the layer's level, and src/inertia/inertial_parameters.cpp, where the
  # header's order moves g++ 12's false -Wstringop-overflow / -Warray-bounds warnings about
  # std::string copies, skip it (SKIP_PRECOMPILE_HEADERS).
  target_precompile_headers(heft_${name} PRIVATE <Eigen/Dense> <algorithm> <cmath> <string> <vector>)
  set(closure ${name})
  foreach(dep IN LISTS arg_DEPENDS)
    if(NOT dep IN_LIST HEFT_LAYERS)
      message(FATAL_ERROR "heft_layer(${name}): '${dep}' is not a layer defined before it")
    endif()
    target_link_libraries(heft_${name} PUBLIC heft_${dep})
    get_property(dep_closure GLOBAL PROPERTY HEFT_LAYER_CLOSURE_${dep})
    list(APPEND closure ${dep_closure})
  endforeach()
  list(REMOVE_DUPLICATES closure)
  set_property(GLOBAL PROPERTY HEFT_LAYER_CLOSURE_${name} ${closure})
  if(arg_LIBRARIES)
    target_link_libraries(heft_${name} PRIVATE ${arg_LIBRARIES})
  endif()
  set_property(GLOBAL PROPERTY HEFT_LAYER_LIBRARIES_${name} ${arg_LIBRARIES})
  list(APPEND HEFT_LAYERS ${name})
  set(HEFT_LAYERS ${HEFT_LAYERS} PARENT_SCOPE)
endfunction()

# core: types, spatial, inertia, the payload model, signal processing, the estimators. Eigen only.
heft_layer(core SOURCES
  src/inertia/inertial_parameters.cpp
  src/inertia/converters.cpp
  src/model/regressor.cpp
  src/model/rigid_payload.cpp
  src/signal/spectrum.cpp
  src/signal/zero_phase_filter.cpp
  src/estimation/batch_least_squares.cpp
  src/estimation/recursive_least_squares.cpp
  src/estimation/recursive_least_squares_biased.cpp
  src/estimation/excitation.cpp
  src/estimation/recursive_total_least_squares.cpp
  src/estimation/recursive_total_least_squares_biased.cpp
  src/estimation/parameter_kalman_filter.cpp
  src/estimation/consistent_estimation.cpp
  src/estimation/bounded_estimation.cpp
  src/estimation/parameter_uncertainty.cpp
  src/estimation/offset_drift.cpp
  src/estimation/change_detection.cpp
  src/estimation/identifiability.cpp
  src/estimation/static_poses.cpp
)
set_source_files_properties(src/inertia/inertial_parameters.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
# heft/version.hpp: generated from project()'s VERSION into the build tree, installed with the rest.
configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/heft/version.hpp @ONLY)
target_include_directories(heft_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
target_link_libraries(heft_core PUBLIC Eigen3::Eigen)
target_compile_features(heft_core PUBLIC cxx_std_20)
# io: logs (CSV; rosbag2 MCAP and ROS 1 bags: zstd, lz4, bz2), results, payload JSON, exports (URDF:
# urdfdom), checkpoints, the Net F/T wire format.
heft_layer(io DEPENDS core LIBRARIES nlohmann_json::nlohmann_json urdfdom::urdfdom_model
  ${HEFT_ZSTD_LINK_LIBRARIES} ${HEFT_LZ4_LINK_LIBRARIES} ${BZIP2_LIBRARIES} SOURCES
  src/io/csv_log.cpp
  src/io/column_map.cpp
  src/io/csv_columns.cpp
  src/io/line_reader.cpp
  src/io/result_json.cpp
  src/io/output_file.cpp
  src/io/trace_writer.cpp
  src/io/payload_json.cpp
  src/io/export.cpp
  src/io/model_export.cpp
  src/io/netft.cpp
  src/io/shape_file.cpp
  src/io/state_archive.cpp
  src/io/mcap_reader.cpp
  src/io/ros_messages.cpp
  src/io/rosbag1_reader.cpp
)
target_include_directories(heft_io PRIVATE ${HEFT_ZSTD_INCLUDE_DIRS} ${HEFT_LZ4_INCLUDE_DIRS} ${BZIP2_INCLUDE_DIRS})
# robot: the kinematic chain and its dynamics, the YAML (yaml-cpp) and URDF (urdfdom) loaders.
heft_layer(robot DEPENDS core io LIBRARIES yaml-cpp urdfdom::urdfdom_model SOURCES
  src/robot/robot_model.cpp
  src/robot/robot.cpp
  src/robot/robot_dynamics.cpp
  src/robot/robot_mass_matrix.cpp
  src/robot/robot_conditioning.cpp
  src/robot/robot_yaml.cpp
  src/robot/robot_urdf.cpp
  src/robot/robot_presets.cpp
)
# Robot::Conditioning is one JacobiSVD off the per-sample path: at -O3 its unit alone takes 31 s to
# compile, at -O2 21 s, with bit-identical results (checked on 4800 random Jacobians of 1 to 12 columns).
set_source_files_properties(src/robot/robot_conditioning.cpp PROPERTIES COMPILE_OPTIONS -O2 SKIP_PRECOMPILE_HEADERS ON)
# sim: the arm and sensor simulator, trajectories, excitation design (NLopt), synthetic logs.
heft_layer(sim DEPENDS core io robot LIBRARIES nlohmann_json::nlohmann_json NLopt::nlopt SOURCES
  src/sim/smooth_motion.cpp
  src/sim/synthetic_log.cpp
  src/sim/arm_simulator.cpp
  src/sim/ft_sensor.cpp
  src/sim/motion_sensors.cpp
  src/sim/trajectory.cpp
  src/sim/excitation_design.cpp
  src/sim/static_pose_design.cpp
  src/sim/compliant_payload.cpp
  src/sim/payload_source.cpp
  src/sim/workshop_tools_data.cpp
  src/sim/simulation.cpp
)
# compliant: the spring-mounted payload's model and identification (heft spring).
heft_layer(compliant DEPENDS core io robot sim LIBRARIES nlohmann_json::nlohmann_json SOURCES
  src/compliant/spring_model.cpp
  src/compliant/spring_identification.cpp
  src/compliant/spring_identification_time.cpp
  src/compliant/spring_identification_time_fit.cpp
  src/compliant/spring_identification_time_covariance.cpp
  src/compliant/spring_identification_sweep.cpp
  src/compliant/spring_identification_sweep_fit.cpp
)
# The spring identifier's time-domain method (a batch Levenberg-Marquardt fit, no per-sample path):
# -O2 (results bit-identical to -O3: the CLI's spring JSON compared), in three units (the method, its
# problem and solver in _time_fit.cpp, its covariance in _time_covariance.cpp) so that none takes over
# 30 s to compile (one took 54 s).
set_source_files_properties(src/compliant/spring_identification_time.cpp
  src/compliant/spring_identification_time_fit.cpp src/compliant/spring_identification_time_covariance.cpp
  PROPERTIES COMPILE_OPTIONS -O2 SKIP_PRECOMPILE_HEADERS ON)

# pipeline: samples conditioned and estimated (the session, heft estimate), compensation, the join.
heft_layer(pipeline DEPENDS core io robot compliant LIBRARIES nlohmann_json::nlohmann_json Threads::Threads SOURCES
  src/pipeline/sample_conditioner.cpp
  src/pipeline/joint_conditioner.cpp
  src/pipeline/estimation_options.cpp
  src/pipeline/estimation_settings.cpp
  src/pipeline/log_estimation.cpp
  src/pipeline/spring_log.cpp
  src/pipeline/payload_prior.cpp
  src/pipeline/compensation.cpp
  src/pipeline/synchronizer.cpp
  src/pipeline/estimation_session.cpp
  src/pipeline/live_estimator.cpp
  src/pipeline/log_health.cpp
  src/pipeline/bag_log.cpp
  src/pipeline/bag_input.cpp
)
# Every layer above core compiles as unity units (CMake's UNITY_BUILD: each unit #includes up to 8 of
# its sources), which share the headers' parse and the templates' instantiation; sources at another -O
# stay out of them (CMake leaves out sources with COMPILE_OPTIONS). core does not: its estimation sources
# instantiate Eigen's decompositions at many fixed sizes, and as one unit g++ takes longer than one by
# one. A layer's sources keep their file-local names distinct so that they can share a unit.
set_target_properties(heft_io heft_robot heft_sim heft_compliant heft_pipeline PROPERTIES UNITY_BUILD ON)

# The umbrella: one library of every layer's objects, what the CLI, Python, tests and an installed
# heft's users link.
add_library(heft)
foreach(layer IN LISTS HEFT_LAYERS)
  target_sources(heft PRIVATE $<TARGET_OBJECTS:heft_${layer}>)
endforeach()
add_library(heft::heft ALIAS heft)
target_include_directories(heft PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# nlohmann_json is header-only and used only inside src/: keep it out of the installed link interface.
# yaml-cpp and urdfdom appear in no public header, but a static heft still needs them at link time.
target_link_libraries(heft PUBLIC Eigen3::Eigen
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> yaml-cpp urdfdom::urdfdom_model NLopt::nlopt Threads::Threads
  ${HEFT_ZSTD_LINK_LIBRARIES} ${HEFT_LZ4_LINK_LIBRARIES} ${BZIP2_LIBRARIES})

# The include check, run before heft links: a build with an upward include fails here, naming it.
find_program(HEFT_PYTHON3 NAMES python3 HINTS /usr/bin)
if(HEFT_PYTHON3)
  add_custom_target(heft_layer_check
    COMMAND ${HEFT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layers.py --root ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "Checking the layers' includes (scripts/check_layers.py)" VERBATIM)
  add_dependencies(heft heft_layer_check)
else()
  message(WARNING "python3 not found: the layer check (scripts/check_layers.py) does not run")
endif()

# The link check (test heft_layer_links): each layer with the layers below it and their external
# libraries alone, linked as a shared library that may leave no symbol undefined.
foreach(layer IN LISTS HEFT_LAYERS)
  get_property(closure GLOBAL PROPERTY HEFT_LAYER_CLOSURE_${layer})
  add_library(heft_link_check_${layer} SHARED EXCLUDE_FROM_ALL)
  foreach(member IN LISTS closure)
    get_property(libraries GLOBAL PROPERTY HEFT_LAYER_LIBRARIES_${member})
    target_sources(heft_link_check_${layer} PRIVATE $<TARGET_OBJECTS:heft_${member}>)
    target_link_libraries(heft_link_check_${layer} PRIVATE ${libraries})
  endforeach()
  target_link_options(heft_link_check_${layer} PRIVATE -Wl,--no-undefined)
  list(APPEND HEFT_LINK_CHECKS heft_link_check_${layer})
endforeach()
add_custom_target(heft_layer_links DEPENDS ${HEFT_LINK_CHECKS})

if(HEFT_BUILD_CLI)
  # heft live's I/O threads and the progress indicator: compiled once, for the CLI and its tests.
  add_library(heft_cli_support STATIC cli/live_io.cpp cli/progress.cpp)
  target_include_directories(heft_cli_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
  target_link_libraries(heft_cli_support PUBLIC heft Threads::Threads)
  target_compile_options(heft_cli_support PRIVATE -Wall -Wextra)
  add_executable(heft_cli cli/main.cpp cli/estimate_command.cpp cli/demo_command.cpp cli/summary.cpp
    cli/excite_command.cpp cli/simulate_command.cpp cli/robot_option.cpp
    cli/spring_command.cpp cli/convergence_plot.cpp
    cli/compensate_command.cpp cli/export_command.cpp cli/join_command.cpp cli/live_command.cpp
    cli/report_command.cpp cli/report_html.cpp cli/poses_command.cpp)
  set_target_properties(heft_cli PROPERTIES OUTPUT_NAME heft)
  # heft live: the options it shares with heft estimate; rosbag2 / ROS 1 bag input.
  target_sources(heft_cli PRIVATE cli/estimation_options.cpp cli/bag_input.cpp)
  target_link_libraries(heft_cli PRIVATE heft heft_cli_support nlohmann_json::nlohmann_json Threads::Threads)
  target_compile_options(heft_cli PRIVATE -Wall -Wextra)
  # CLI11, nlohmann/json and Eigen, which every command's unit parses, precompiled once.
  target_precompile_headers(heft_cli PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <Eigen/Dense> <string> <vector>)
  # The commands' sources as unity units, as the layers above core are.
  set_target_properties(heft_cli PROPERTIES UNITY_BUILD ON)
  install(TARGETS heft_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# Installation and the exported CMake package: find_package(heft) gives heft::heft.
# `cmake --install` puts the headers, libheft, the heft CLI, the CMake package and heft.pc under the
# prefix (docs/packaging.md); tests/package/package_test.sh builds a consumer against it both ways.
include(CMakePackageConfigHelpers)
# The installed headers use C++20: consumers of heft::heft compile with it too.
target_compile_features(heft PUBLIC cxx_std_20)
install(TARGETS heft EXPORT heftTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/heft DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/heft/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/heft)
install(EXPORT heftTargets NAMESPACE heft:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/heft)
configure_package_config_file(cmake/heftConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/heftConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/heft)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/heftConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/heftConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/heftConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/heft)
# pkg-config: heft.pc finds its prefix from its own location (${pcfiledir}), so the installed tree
# can be moved (cmake --install --prefix, the .deb's /usr). A static libheft needs its dependencies
# on every link line, so they are public requirements then, private ones for a shared libheft.
get_target_property(HEFT_LIBRARY_TYPE heft TYPE)
set(HEFT_PC_DEPENDENCIES "yaml-cpp, urdfdom, nlopt, libzstd, liblz4")
# libbz2 has no .pc file on Debian: -lbz2 by hand; threads (log_estimation.cpp) as -pthread.
if(HEFT_LIBRARY_TYPE STREQUAL "STATIC_LIBRARY")
  set(HEFT_PC_REQUIRES ", ${HEFT_PC_DEPENDENCIES}")
  set(HEFT_PC_REQUIRES_PRIVATE "")
  set(HEFT_PC_LIBS " -lbz2 -pthread")
  set(HEFT_PC_LIBS_PRIVATE "")
else()
  set(HEFT_PC_REQUIRES "")
  set(HEFT_PC_REQUIRES_PRIVATE "${HEFT_PC_DEPENDENCIES}")
  set(HEFT_PC_LIBS "")
  set(HEFT_PC_LIBS_PRIVATE "-lbz2 -pthread")
endif()
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(HEFT_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(HEFT_PC_LIBDIR "${CMAKE_INSTALL_FULL_LIBDIR}")
  set(HEFT_PC_INCLUDEDIR "${CMAKE_INSTALL_FULL_INCLUDEDIR}")
else()
  # ${pcfiledir} is <prefix>/<libdir>/pkgconfig: one ".." per component of libdir, one for pkgconfig.
  set(HEFT_PC_PREFIX "\${pcfiledir}/..")
  string(REPLACE "/" ";" _heft_libdir_parts "${CMAKE_INSTALL_LIBDIR}")
  foreach(_part IN LISTS _heft_libdir_parts)
    if(NOT _part STREQUAL "")
      string(APPEND HEFT_PC_PREFIX "/..")
    endif()
  endforeach()
  set(HEFT_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
  set(HEFT_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
configure_file(cmake/heft.pc.in ${CMAKE_CURRENT_BINARY_DIR}/heft.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/heft.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
option(HEFT_BUILD_EXAMPLES "Build the examples (examples/)" OFF)
if(HEFT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(HEFT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HEFT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(HEFT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# Debian package: `cpack -G DEB` in the build directory (scripts/package.sh builds one from scratch;
# docs/packaging.md says what it holds and how it was checked). Depends: the shared libraries the
# binaries link (dpkg-shlibdeps: libc6, libstdc++6, libyaml-cpp0.7, liburdfdom-model, libnlopt0 …);
# Recommends: the -dev packages a program built against the installed libheft.a needs.
set(HEFT_PACKAGE_MAINTAINER "heft developers <heft@localhost>" CACHE STRING "Maintainer field of the .deb")
set(CPACK_PACKAGE_NAME heft)
set(CPACK_PACKAGE_VENDOR heft)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION "heft estimates a robot payload's mass, centre of mass and inertia (and the F/T
sensor's offsets) from wrist force/torque data and the sensor's motion. This package holds the heft
command-line tool, the static C++ library libheft.a with its headers, a CMake package
(find_package(heft)) and a pkg-config file (heft.pc).")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${HEFT_PACKAGE_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libeigen3-dev (>= 3.4), libyaml-cpp-dev, liburdfdom-dev, libnlopt-dev, pkg-config")
include(CPack)
