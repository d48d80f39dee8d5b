find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)
# Orocos KDL is the reference the robot benchmarks are measured against, in the same run.
# bench_main.cpp: the main, which ends the run with the ratios to the references (bench_reference.hpp).
add_executable(heft_bench bench_main.cpp bench_regressor.cpp bench_estimators.cpp bench_csv.cpp bench_robot.cpp)
target_include_directories(heft_bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(heft_bench PRIVATE heft benchmark::benchmark ${orocos_kdl_LIBRARIES})

# The accuracy benchmark (docs/accuracy.md; scripts/accuracy.sh regenerates the tables).
add_executable(heft_accuracy accuracy_benchmark.cpp)
target_link_libraries(heft_accuracy PRIVATE heft)

# Nadeau et al.'s protocol (docs/accuracy.md, "The Nadeau et al. protocol").
add_executable(heft_protocol protocol_benchmark.cpp)
target_link_libraries(heft_protocol PRIVATE heft)
target_compile_definitions(heft_protocol PRIVATE HEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# heft live through a pipe and with a simulated Net F/T, beside heft estimate (docs/live.md).
find_package(Threads REQUIRED)
add_executable(heft_live_bench live_benchmark.cpp)
target_link_libraries(heft_live_bench PRIVATE heft Threads::Threads)
