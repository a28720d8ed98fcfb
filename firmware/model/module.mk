# firmware/model: the robot model (C++17 + Eigen + urdfdom behind the C header model.h),
# its tests (tests/model) and its tools (tools/model: armctl-model).
# Firmware links $(MODEL_OBJS) and $(MODEL_LIBS).

MODEL_EIGEN_CFLAGS := $(shell pkg-config --cflags-only-I eigen3 2>/dev/null | sed 's/-I/-isystem /g')
# urdfdom's -I is /usr/include on Debian: -isystem on it would break #include_next, so drop it
MODEL_URDF_CFLAGS  := $(addprefix -isystem ,$(filter-out /usr/include,$(realpath $(patsubst -I%,%,$(shell pkg-config --cflags-only-I urdfdom 2>/dev/null)))))
MODEL_LIBS         := $(shell pkg-config --libs urdfdom 2>/dev/null)
# EIGEN_RUNTIME_NO_MALLOC: Eigen checks every heap request against a flag the no-allocation
# test clears (tests/model/test_model_alloc.cpp); EIGEN_DONT_PARALLELIZE: no threads inside.
MODEL_DEFS         := -DEIGEN_RUNTIME_NO_MALLOC -DEIGEN_DONT_PARALLELIZE -DEIGEN_NO_DEBUG
# -O3: the dynamics are the controller's inner loop (bench/: make bench)
MOD_CXXFLAGS_firmware/model := -O3 $(MODEL_EIGEN_CFLAGS) $(MODEL_URDF_CFLAGS) $(MODEL_DEFS)

MODEL_SRCS := firmware/model/model.cpp
MODEL_OBJS := $(call objs,$(MODEL_SRCS))
MODEL_TOBJS := $(call tobjs,$(MODEL_SRCS))
# the test build keeps Eigen's assertions (the no-malloc check is one)
$(MODEL_TOBJS): MOD_CXXFLAGS_firmware/model := $(MODEL_EIGEN_CFLAGS) $(MODEL_URDF_CFLAGS) -DEIGEN_RUNTIME_NO_MALLOC -DEIGEN_DONT_PARALLELIZE

# tools/model: armctl-model (the model as a user inspects it)
MOD_CFLAGS_tools/model := -Ifirmware/model
ARMCTL_MODEL_BIN := $(BIN)/armctl-model
$(ARMCTL_MODEL_BIN): $(call objs,tools/model/armctl_model.c) $(MODEL_OBJS)
	@mkdir -p $(@D)
	$(CXX) -o $@ $^ $(MODEL_LIBS) -lm
ALL_BINS += $(ARMCTL_MODEL_BIN)

# tools/model/modelcheck.py: the Tang & Tourassis study (needs numpy; matplotlib for --png)
MODELCHECK_BIN := $(BIN)/modelcheck
$(MODELCHECK_BIN): tools/model/modelcheck.py
	@mkdir -p $(@D)
	@printf '#!/usr/bin/env bash\nexec "%s/.venv/bin/python" "%s/tools/model/modelcheck.py" "$$@"\n' "$(CURDIR)" "$(CURDIR)" > $@
	@chmod +x $@
ALL_BINS += $(MODELCHECK_BIN)

# tests/model
MOD_CFLAGS_tests/model   := -Ifirmware/model -DARMCTL_SRC_DIR='"$(CURDIR)"'
MOD_CXXFLAGS_tests/model := -Ifirmware/model $(MODEL_EIGEN_CFLAGS) -DEIGEN_RUNTIME_NO_MALLOC -DEIGEN_DONT_PARALLELIZE -DARMCTL_SRC_DIR='"$(CURDIR)"'

MODEL_TEST_COMMON := $(call tobjs,tests/model/closed_forms.c tests/model/model_fixtures.c)

$(B)/test/bin/test_model: $(call tobjs,tests/model/test_model.c) $(MODEL_TEST_COMMON) $(MODEL_TOBJS)
	@mkdir -p $(@D)
	$(CXX) $(SAN) -o $@ $^ $(MODEL_LIBS) -lcmocka -lm

$(B)/test/bin/test_model_alloc: $(call tobjs,tests/model/test_model_alloc.cpp) $(MODEL_TOBJS)
	@mkdir -p $(@D)
	$(CXX) $(SAN) -o $@ $^ $(MODEL_LIBS) -lcmocka -lm \
	    -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=free

# the shipped configs (firmware/config.c) and URDFs build one model
$(B)/test/bin/test_model_config: $(call tobjs,tests/model/test_model_config.c tests/model/model_fixtures.c firmware/config.c) $(MODEL_TOBJS)
	@mkdir -p $(@D)
	$(CXX) $(SAN) -o $@ $^ $(MODEL_LIBS) $(shell pkg-config --libs libcyaml 2>/dev/null) -lcmocka -lm

# Agreement with Pinocchio (Python bindings, PyPI pin) through armctl-model's JSON; skips
# (exit 0, says so) where pin is not installed.
$(B)/test/bin/test_model_pinocchio: tests/model/test_model_pinocchio.py $(ARMCTL_MODEL_BIN)
	@mkdir -p $(@D)
	@printf '#!/usr/bin/env bash\nexec "%s/.venv/bin/python" "%s/tests/model/test_model_pinocchio.py" "%s" "$$@"\n' \
	    "$(CURDIR)" "$(CURDIR)" "$(abspath $(ARMCTL_MODEL_BIN))" > $@
	@chmod +x $@

# modelcheck reproduces the paper's figures (numpy from .venv)
$(B)/test/bin/test_modelcheck: tests/model/test_modelcheck.py tools/model/modelcheck.py $(ARMCTL_MODEL_BIN)
	@mkdir -p $(@D)
	@printf '#!/usr/bin/env bash\nexec "%s/.venv/bin/python" "%s/tests/model/test_modelcheck.py" "%s" "$$@"\n' \
	    "$(CURDIR)" "$(CURDIR)" "$(abspath $(ARMCTL_MODEL_BIN))" > $@
	@chmod +x $@

TEST_BINS += $(B)/test/bin/test_model $(B)/test/bin/test_model_alloc $(B)/test/bin/test_model_config $(B)/test/bin/test_model_pinocchio \
             $(B)/test/bin/test_modelcheck
