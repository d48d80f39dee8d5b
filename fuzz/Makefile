# heft's libFuzzer targets, built by scripts/fuzz.sh (not through CMake): the library sources the
# targets need, compiled with clang++-14 under the fuzzer's coverage instrumentation, AddressSanitizer
# and UndefinedBehaviorSanitizer, into $(OUT). Header dependencies come from -MMD, so a rebuild
# recompiles only what changed.
#   make -C fuzz OUT=/abs/path/build-fuzz [-jN]
ROOT := $(abspath ..)
OUT ?= $(ROOT)/build-fuzz
CXX := clang++-14
SAN := -fsanitize=address,undefined -fno-sanitize-recover=all
CXXFLAGS := -std=c++20 -gline-tables-only -O1 -fno-omit-frame-pointer $(SAN) -I$(ROOT)/include -I$(ROOT)/src \
  -I/usr/include/eigen3 -I$(ROOT)/fuzz
LIBS := -lyaml-cpp -lurdfdom_model -lconsole_bridge -lnlopt -lzstd -llz4 -lbz2 -lpthread

TARGETS := fuzz_csv_log fuzz_live_lines fuzz_robot_yaml fuzz_robot_urdf fuzz_payload_json fuzz_rdt \
  fuzz_checkpoint fuzz_join fuzz_output fuzz_mcap fuzz_shape

# The library sources the targets reach: exactly the archive members some target's link pulls in
# (checked with -Wl,-Map on all targets; a missing one shows as an undefined symbol at link time, an
# unneeded one only costs build time).
LIB_SRCS := io/csv_log.cpp io/shape_file.cpp pipeline/payload_prior.cpp io/mcap_reader.cpp io/ros_messages.cpp io/rosbag1_reader.cpp pipeline/bag_log.cpp io/column_map.cpp io/csv_columns.cpp io/line_reader.cpp io/output_file.cpp io/trace_writer.cpp io/netft.cpp io/state_archive.cpp io/export.cpp io/model_export.cpp io/payload_json.cpp \
  robot/robot.cpp robot/robot_dynamics.cpp \
  robot/robot_model.cpp robot/robot_presets.cpp robot/robot_urdf.cpp robot/robot_yaml.cpp \
  pipeline/estimation_session.cpp pipeline/estimation_options.cpp pipeline/sample_conditioner.cpp \
  pipeline/joint_conditioner.cpp pipeline/synchronizer.cpp pipeline/compensation.cpp pipeline/log_health.cpp \
  estimation/batch_least_squares.cpp estimation/recursive_least_squares.cpp \
  estimation/recursive_least_squares_biased.cpp estimation/recursive_total_least_squares.cpp \
  estimation/recursive_total_least_squares_biased.cpp estimation/parameter_kalman_filter.cpp \
  estimation/parameter_uncertainty.cpp estimation/excitation.cpp estimation/consistent_estimation.cpp estimation/bounded_estimation.cpp estimation/change_detection.cpp estimation/identifiability.cpp estimation/static_poses.cpp estimation/offset_drift.cpp \
  inertia/inertial_parameters.cpp inertia/converters.cpp model/regressor.cpp \
  signal/zero_phase_filter.cpp

# The library sources are compiled as a few unity units (each #includes a group of them): under
# ASan + UBSan most of a unit's time is code generation for the Eigen templates it instantiates, and
# a unit generates each once, however many of its sources use it (the 14 estimation sources: 157 s
# of CPU as one unit, 251 s as two, 312 s one by one). The sources' file-local names are distinct
# within a group so that they can share a unit. The largest group first: with `make -j2` it takes
# one core while the other three follow one another on the other.
UNITY_numeric := $(filter estimation/% inertia/% model/% signal/%,$(LIB_SRCS))
UNITY_pipeline := $(filter pipeline/%,$(LIB_SRCS))
UNITY_io := $(filter io/%,$(LIB_SRCS))
UNITY_robot := $(filter robot/%,$(LIB_SRCS))
UNITY_GROUPS := numeric pipeline io robot
ifneq ($(sort $(LIB_SRCS)),$(sort $(foreach g,$(UNITY_GROUPS),$(UNITY_$(g)))))
  $(error fuzz/Makefile: the unity groups do not cover LIB_SRCS exactly)
endif

LIB_OBJS := $(addprefix $(OUT)/unity/,$(addsuffix .o,$(UNITY_GROUPS)))

all: $(addprefix $(OUT)/,$(TARGETS))

$(OUT)/unity/%.cpp: $(ROOT)/fuzz/Makefile
	@mkdir -p $(dir $@)
	printf '#include "%s"\n' $(UNITY_$*) > $@

$(OUT)/unity/%.o: $(OUT)/unity/%.cpp
	$(CXX) $(CXXFLAGS) -fsanitize=fuzzer-no-link -MMD -MP -c $< -o $@

$(OUT)/obj/fuzz/%.o: $(ROOT)/fuzz/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -fsanitize=fuzzer-no-link -MMD -MP -c $< -o $@

$(OUT)/libheft_fuzz.a: $(LIB_OBJS)
	rm -f $@
	ar qc $@ $^

$(OUT)/fuzz_%: $(OUT)/obj/fuzz/fuzz_%.o $(OUT)/libheft_fuzz.a
	$(CXX) $(CXXFLAGS) -fsanitize=fuzzer $< $(OUT)/libheft_fuzz.a $(LIBS) -o $@

-include $(LIB_OBJS:.o=.d) $(addprefix $(OUT)/obj/fuzz/,$(addsuffix .d,$(TARGETS)))

.PHONY: all
.SECONDARY:
