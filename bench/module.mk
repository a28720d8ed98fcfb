# bench: `make bench` prints the dynamics table (ours vs Orocos KDL vs Pinocchio).
# Needs Debian liborocos-kdl-dev (KDL) and PyPI pin in .venv (Pinocchio's C++ API under
# site-packages/cmeel.prefix). Built only by `make bench`: one Pinocchio translation unit
# takes about two minutes to compile.
BENCH_STATES ?= 100000
BENCH_ROBOTS ?= two_link_planar puma560 seven_dof_arm
BENCH_DIR    := $(B)/bench
PIN_PREFIX    = $(firstword $(wildcard .venv/lib/python3*/site-packages/cmeel.prefix))
PIN_CXXFLAGS  = -std=c++17 -O3 -DNDEBUG -g0 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 \
                -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM \
                $(MODEL_EIGEN_CFLAGS) -isystem $(PIN_PREFIX)/include -Wall -Wextra
PIN_LIBS      = -L$(PIN_PREFIX)/lib -Wl,-rpath,$(CURDIR)/$(PIN_PREFIX)/lib -lpinocchio_parsers -lpinocchio_default
KDL_CFLAGS    = $(shell pkg-config --cflags orocos-kdl 2>/dev/null | sed 's/-I/-isystem /g')
KDL_LIBS      = $(shell pkg-config --libs orocos-kdl 2>/dev/null || echo -lorocos-kdl)

$(BENCH_DIR)/bench_pinocchio: bench/bench_pinocchio.cpp bench/bench_common.h
	@mkdir -p $(@D)
	@test -n "$(PIN_PREFIX)" || { echo "bench: Pinocchio not found: .venv/bin/pip install pin" >&2; exit 1; }
	@echo "bench: compiling the Pinocchio side (about two minutes)"
	$(CXX) $(PIN_CXXFLAGS) -o $@ $< $(PIN_LIBS)

# (this file is read before firmware/model/module.mk: name the model's object directly)
BENCH_MODEL_OBJS := $(call objs,firmware/model/model.cpp)
$(BENCH_DIR)/bench_dynamics: bench/bench_dynamics.cpp bench/bench_common.h $(BENCH_MODEL_OBJS)
	@mkdir -p $(@D)
	$(CXX) -std=c++17 -O3 -DNDEBUG $(WARN) -Ihal -Ifirmware/model $(MODEL_EIGEN_CFLAGS) $(MODEL_URDF_CFLAGS) $(KDL_CFLAGS) \
	    -o $@ bench/bench_dynamics.cpp $(BENCH_MODEL_OBJS) $(KDL_LIBS) $(MODEL_LIBS)

bench: deps
	@$(MAKE) --no-print-directory all $(BENCH_DIR)/bench_dynamics $(BENCH_DIR)/bench_pinocchio
	@$(BENCH_DIR)/bench_dynamics --states $(BENCH_DIR) $(BENCH_STATES) $(BENCH_ROBOTS)
	@$(BENCH_DIR)/bench_pinocchio $(BENCH_DIR) $(BENCH_ROBOTS) > /dev/null
	@$(BENCH_DIR)/bench_dynamics $(BENCH_DIR) $(BENCH_ROBOTS)
	@tools/bench/loop_timing.sh
