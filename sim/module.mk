# sim/: armsim, the Bullet (double precision) virtual plant, and its tests (tests/sim).
#   sim/plant.{h,cpp}  URDF -> btMultiBody, step, state (no bus, no LCM: the tests link it)
#   sim/main.cpp       drive emulation on the bus, lockstep / free-running, LCM ground truth
# Needs from other modules: LCM_OBJS (lcmtypes), HAL_OBJS (hal), FW_CONFIG_OBJS (firmware).

# Bullet's .pc also adds -I/usr/include, which must not become -isystem (#include_next breaks)
SIM_BULLET_PC     := $(shell pkg-config --cflags bullet-float64 2>/dev/null)
SIM_BULLET_CFLAGS := $(filter -D%,$(SIM_BULLET_PC)) \
    $(addprefix -isystem ,$(filter-out /usr/include,$(realpath $(patsubst -I%,%,$(filter -I%,$(SIM_BULLET_PC))))))
SIM_LIBS          := $(shell pkg-config --libs bullet-float64 urdfdom 2>/dev/null)
MOD_CXXFLAGS_sim  := $(SIM_BULLET_CFLAGS)

SIM_PLANT_SRCS := sim/plant.cpp
SIM_SRCS       := $(SIM_PLANT_SRCS) sim/main.cpp

$(BIN)/armsim: $(call objs,$(SIM_SRCS)) $(LCM_OBJS) $(HAL_OBJS) $(FW_CONFIG_OBJS)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_ALL) -o $@ $^ $(SIM_LIBS) $(FW_LIBS) $(PKG_LIBS) -lm

ALL_BINS += $(BIN)/armsim

# tests/sim: the plant against the textbook closed forms (CMocka, ASan/UBSan)
MOD_CFLAGS_tests/sim := -Isim -DARMCTL_SRC_DIR='"$(CURDIR)"'

$(B)/test/bin/test_sim_plant: $(call tobjs,tests/sim/test_sim_plant.c $(SIM_PLANT_SRCS))
	@mkdir -p $(@D)
	$(CXX) $(SAN) -o $@ $^ $(SIM_LIBS) -lcmocka -lm

TEST_BINS += $(B)/test/bin/test_sim_plant
