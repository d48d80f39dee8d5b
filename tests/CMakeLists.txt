find_package(GTest REQUIRED)
find_package(orocos_kdl REQUIRED)
include(GoogleTest)

# The tests' shared helpers (tests/support/), compiled once for every test binary that uses them.
add_library(heft_test_support STATIC
  support/test_payloads.cpp
  support/joint_log.cpp
  support/test_robots.cpp
  support/fake_netft.cpp)
target_include_directories(heft_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(heft_test_support PUBLIC heft GTest::gtest)

# The headers nearly every test unit parses (GoogleTest, Eigen, nlohmann/json and the standard
# library's), precompiled once per test binary: about a second less per unit on the 2-core machine.
set(HEFT_TEST_PCH <gtest/gtest.h> <Eigen/Dense> <nlohmann/json.hpp> <algorithm> <cmath> <filesystem>
  <fstream> <random> <sstream> <string> <vector>)

# Unit tests of the library, mirroring include/heft/<area>.
add_executable(heft_unit_tests
  inertia/inertial_parameters_test.cpp
  inertia/converters_test.cpp
  model/regressor_test.cpp
  sim/smooth_motion_test.cpp
  estimation/batch_least_squares_test.cpp
  estimation/recursive_least_squares_test.cpp
  estimation/excitation_test.cpp
  signal/spectrum_test.cpp
  signal/zero_phase_filter_test.cpp
  io/csv_log_test.cpp
  io/column_map_test.cpp
  io/line_reader_test.cpp
  io/mcap_reader_test.cpp
  pipeline/log_estimation_test.cpp
  pipeline/joint_log_estimation_test.cpp
  robot/robot_loader_test.cpp
  robot/robot_identities_test.cpp
  robot/robot_algorithms_test.cpp
  sim/arm_simulator_test.cpp
  sim/ft_sensor_test.cpp
  sim/motion_sensors_test.cpp
  sim/trajectory_test.cpp
  sim/excitation_design_test.cpp
  sim/compliant_payload_test.cpp
  sim/simulation_test.cpp
  sim/payload_source_test.cpp
  sim/workshop_tools_test.cpp
  estimation/rtls_test.cpp
  estimation/kalman_filter_test.cpp
  estimation/consistent_estimation_test.cpp
  estimation/bounded_estimation_test.cpp io/shape_file_test.cpp pipeline/payload_prior_test.cpp
  estimation/parameter_uncertainty_test.cpp
  compliant/spring_model_test.cpp
  compliant/spring_identification_test.cpp
  compliant/spring_split_half_test.cpp
  compliant/spring_matrix_test.cpp
  estimation/change_detection_test.cpp
  pipeline/compensation_test.cpp
  io/netft_test.cpp
  pipeline/synchronizer_test.cpp
  io/state_archive_test.cpp
  io/output_file_test.cpp
  pipeline/estimation_session_test.cpp
  pipeline/live_estimator_test.cpp
  pipeline/offset_drift_test.cpp
  pipeline/static_poses_test.cpp
  pipeline/diagnostics_test.cpp
  pipeline/log_health_test.cpp
  pipeline/estimation_settings_test.cpp
  faults/library_faults_test.cpp
  estimation/identifiability_test.cpp
  compliant/spring_a19_test.cpp
)
# ${PROJECT_SOURCE_DIR}/src: white-box tests of the pipeline's internal headers (log_health_test.cpp).
target_include_directories(heft_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(heft_unit_tests PRIVATE heft heft_test_support GTest::gtest_main
  ${HEFT_ZSTD_LINK_LIBRARIES} ${HEFT_LZ4_LINK_LIBRARIES})  # io/mcap_reader_test.cpp compresses chunks
target_precompile_headers(heft_unit_tests PRIVATE ${HEFT_TEST_PCH})
# The test binaries compile as unity units (each #includes up to 8 of their sources), as the library's
# layers above core do: a binary's test files keep their file-local names distinct, and helpers several
# of them need live in tests/support.
set_target_properties(heft_unit_tests PROPERTIES UNITY_BUILD ON)
# There the header's order moves g++ 12's false -Wstringop-overflow warning about std::string copies.
set_source_files_properties(io/output_file_test.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
target_compile_definitions(heft_unit_tests PRIVATE HEFT_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  HEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(heft_unit_tests DISCOVERY_TIMEOUT 60)

# Allocation test: its own binary, because it replaces the global operator new.
add_executable(heft_alloc_tests estimation/no_allocation_test.cpp)
target_include_directories(heft_alloc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(heft_alloc_tests PRIVATE heft heft_test_support GTest::gtest_main)
gtest_discover_tests(heft_alloc_tests DISCOVERY_TIMEOUT 60)

# Independent oracles: MuJoCo 2.2 (and later Orocos KDL).
add_executable(heft_oracle_tests
  support/mujoco_payload_sim.cpp
  oracle/mujoco_wrench_test.cpp
  oracle/mujoco_estimation_test.cpp
  oracle/mujoco_joint_log_test.cpp
  support/mujoco_robot.cpp
  robot/mujoco_robot_oracle_test.cpp
  robot/kdl_oracle_test.cpp
  oracle/mujoco_arm_sim_test.cpp
  oracle/mujoco_compliant_test.cpp
  oracle/mujoco_spring_test.cpp
  io/export_test.cpp
)
target_include_directories(heft_oracle_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(heft_oracle_tests PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(heft_oracle_tests PRIVATE heft heft_test_support GTest::gtest_main mujoco ${orocos_kdl_LIBRARIES}
  urdfdom::urdfdom_model)  # the makers' URDFs parsed for KDL (robot/kdl_oracle_test.cpp)
target_precompile_headers(heft_oracle_tests PRIVATE ${HEFT_TEST_PCH})
set_target_properties(heft_oracle_tests PROPERTIES UNITY_BUILD ON)
# The two MuJoCo harnesses (tests/support) keep their own file-local helpers: each compiles alone.
set_source_files_properties(support/mujoco_payload_sim.cpp support/mujoco_robot.cpp PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON)
target_compile_definitions(heft_oracle_tests PRIVATE HEFT_HAVE_ROBOT_PRESETS)
target_compile_definitions(heft_oracle_tests PRIVATE HEFT_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  HEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(heft_oracle_tests DISCOVERY_TIMEOUT 60)

# The command line, run as a user would run it.
if(HEFT_BUILD_CLI)
  add_executable(heft_cli_tests cli/cli_test.cpp cli/excite_cli_test.cpp cli/simulate_cli_test.cpp
    cli/demo_cli_test.cpp cli/spring_cli_test.cpp
    cli/compensate_cli_test.cpp cli/export_cli_test.cpp cli/join_cli_test.cpp cli/live_cli_test.cpp
    cli/report_cli_test.cpp cli/faults_cli_test.cpp cli/live_durability_test.cpp
    cli/real_data_cli_test.cpp cli/output_cli_test.cpp cli/diagnostics_cli_test.cpp cli/static_cli_test.cpp
    cli/hostile_input_cli_test.cpp cli/drift_cli_test.cpp cli/bounds_cli_test.cpp cli/columns_cli_test.cpp
    cli/bag_cli_test.cpp)
  target_include_directories(heft_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/cli)
  # heft_cli_support: live_io's UdpLineFeeder is tested on its own (live_cli_test.cpp).
  target_link_libraries(heft_cli_tests PRIVATE heft heft_cli_support heft_test_support GTest::gtest_main
    nlohmann_json::nlohmann_json Threads::Threads)
  target_precompile_headers(heft_cli_tests PRIVATE ${HEFT_TEST_PCH})
  set_target_properties(heft_cli_tests PROPERTIES UNITY_BUILD ON)
  target_compile_definitions(heft_cli_tests PRIVATE
    HEFT_CLI_PATH="$<TARGET_FILE:heft_cli>"
    HEFT_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    HEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The measured logs under tests/data (each with its licence): only this file reads them.
  set_source_files_properties(cli/real_data_cli_test.cpp PROPERTIES
    COMPILE_DEFINITIONS "HEFT_REAL_DATA_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/data\"")
  add_dependencies(heft_cli_tests heft_cli)
  gtest_discover_tests(heft_cli_tests DISCOVERY_TIMEOUT 60)
endif()

# The layers (docs/architecture.md "Layers"): the include check on the tree and on copies with planted
# violations, the link check of every layer and a planted call upwards that must fail to link.
if(HEFT_PYTHON3)
  add_test(NAME heft_layer_includes
    COMMAND ${HEFT_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --root ${PROJECT_SOURCE_DIR})
  add_test(NAME heft_layer_includes_planted
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/planted_test.sh ${PROJECT_SOURCE_DIR} ${HEFT_PYTHON3})
endif()
add_test(NAME heft_layer_links COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target heft_layer_links)
# Linking the object library heft_core directly adds its objects (and its include directories).
add_library(heft_link_check_planted SHARED EXCLUDE_FROM_ALL layers/planted_upward_call.cpp)
target_link_libraries(heft_link_check_planted PRIVATE heft_core)
target_link_options(heft_link_check_planted PRIVATE -Wl,--no-undefined)
add_test(NAME heft_layer_links_planted
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/planted_link_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(heft_layer_links heft_layer_links_planted PROPERTIES TIMEOUT 600 LABELS layers)

# The installed package used as a user would (tests/package/package_test.sh: cmake --install
# into a temporary prefix, then a consumer and examples/ through find_package and through pkg-config).
add_test(NAME heft_package_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/package_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(heft_package_consumer PROPERTIES TIMEOUT 300 LABELS package COST 12)
# ... and the CLI's progress indicator (cli/progress.hpp): unit tests and the binary on a pipe and a pty.
if(HEFT_BUILD_CLI)
  add_executable(heft_progress_tests cli/progress_test.cpp)
  target_include_directories(heft_progress_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/cli)
  target_link_libraries(heft_progress_tests PRIVATE heft_cli_support GTest::gtest_main)
  target_compile_definitions(heft_progress_tests PRIVATE
    HEFT_CLI_PATH="$<TARGET_FILE:heft_cli>"
    HEFT_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  add_dependencies(heft_progress_tests heft_cli)
  gtest_discover_tests(heft_progress_tests DISCOVERY_TIMEOUT 60)
endif()
# The long GoogleTest cases' COST (CTest starts the costliest first under -j): set in a file CTest
# includes after the discovered tests (tests/test_costs.cmake says why).
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/test_costs.cmake)
# the soak mode of heft live, short (scripts/soak.sh; hours by hand: docs/hardening.md "Soak").
if(HEFT_BUILD_CLI)
  add_test(NAME heft_soak_short
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh --minutes 1.5 --heft $<TARGET_FILE:heft_cli>
            --out ${CMAKE_CURRENT_BINARY_DIR}/soak)
  # RUN_SERIAL: the soak measures memory and per-sample wall time, so nothing else runs beside it
  # (started together with the fuzz smoke, its Push p50 drifted +37 % with the machine's load).
  # The highest COST: it starts first, alone, instead of waiting at the tail for both slots to free.
  set_tests_properties(heft_soak_short PROPERTIES TIMEOUT 300 LABELS soak RUN_SERIAL TRUE COST 1000)
endif()
# ROS 2 bags written by the MCAP reference implementation (@mcap/core from npm, run with Node) give
# the estimate the same log as CSV gives, to 1e-12 (tests/oracle/mcap_oracle_test.sh); npm ci installs
# the pinned packages into build/tests/mcap_oracle/npm. Skipped (exit 77) only without node or npm.
if(HEFT_BUILD_CLI)
  add_test(NAME heft_mcap_oracle
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/oracle/mcap_oracle_test.sh $<TARGET_FILE:heft_cli>
            ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(heft_mcap_oracle PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 LABELS oracle COST 11)
  # ... and ROS 1 bags written by ROS 1's rosbag (Debian's python3-rosbag; skipped without it).
  add_test(NAME heft_rosbag1_oracle
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/oracle/rosbag1_oracle_test.sh $<TARGET_FILE:heft_cli>
            ${CMAKE_CURRENT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(heft_rosbag1_oracle PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 LABELS oracle)
endif()
# The libFuzzer targets (fuzz/, scripts/fuzz.sh; docs/hardening.md): every regression input
# replayed, then ~10 s of fuzzing per target from its corpus. Built with clang++-14 into build-fuzz/
# beside the sources; skipped (exit 77) where clang-14 or libclang-rt-14-dev is missing.
add_test(NAME heft_fuzz_smoke COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --smoke)
# COST: CTest starts the costliest tests first under -j, so this long one overlaps the short ones.
set_tests_properties(heft_fuzz_smoke PROPERTIES TIMEOUT 1800 SKIP_RETURN_CODE 77 LABELS fuzz COST 400)
