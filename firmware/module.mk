# firmware/: the controller. FW_CORE_OBJS is everything but main (tests link it).
FW_CONFIG_SRCS := firmware/config.c
FW_CORE_SRCS   := $(FW_CONFIG_SRCS) firmware/pid.c firmware/estimator.c firmware/traj.c firmware/law.c \
                  firmware/ctl.c firmware/telemetry.c
FW_CONFIG_OBJS  := $(call objs,$(FW_CONFIG_SRCS))
FW_CONFIG_TOBJS := $(call tobjs,$(FW_CONFIG_SRCS))
FW_CORE_OBJS    := $(call objs,$(FW_CORE_SRCS))
FW_CORE_TOBJS   := $(call tobjs,$(FW_CORE_SRCS))
FW_LIBS         := -lyaml -lm
MOD_CFLAGS_firmware := -Ifirmware/model

# the model is C++ (firmware/model/module.mk is included before this file): link with $(CXX)
ALL_BINS += $(BIN)/armctl
$(BIN)/armctl: $(call objs,firmware/main.c firmware/robot_model.c) $(FW_CORE_OBJS) $(HAL_OBJS) $(LCM_OBJS) $(MODEL_OBJS)
	@mkdir -p $(@D)
	$(CXX) -pthread -o $@ $^ $(PKG_LIBS) $(MODEL_LIBS) $(FW_LIBS)
