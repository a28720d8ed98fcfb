# tests/firmware: CMocka tests of firmware/ (config, pid, traj, estimator) and the RT-path
# proof (test_rt_path: ctl_tick neither allocates, prints, locks nor publishes), ASan/UBSan.
MOD_CFLAGS_tests/firmware := -DARMCTL_SRC_DIR='"$(CURDIR)"'

TESTS_FW := test_config test_pid test_traj test_estimator test_rt_path

$(B)/test/bin/test_config: $(call tobjs,tests/firmware/test_config.c) $(FW_CONFIG_TOBJS) $(HAL_TOBJS)
	@mkdir -p $(@D)
	$(CC) $(SAN) -o $@ $^ $(PKG_LIBS) $(FW_LIBS) -lcmocka -lm

$(B)/test/bin/test_pid: $(call tobjs,tests/firmware/test_pid.c firmware/pid.c)
	@mkdir -p $(@D)
	$(CC) $(SAN) -o $@ $^ -lcmocka -lm

$(B)/test/bin/test_traj: $(call tobjs,tests/firmware/test_traj.c firmware/traj.c)
	@mkdir -p $(@D)
	$(CC) $(SAN) -o $@ $^ -lcmocka -lm

$(B)/test/bin/test_estimator: $(call tobjs,tests/firmware/test_estimator.c firmware/estimator.c)
	@mkdir -p $(@D)
	$(CC) $(SAN) -o $@ $^ -lcmocka -lm

# every call that must not happen on the RT thread is wrapped and counted while in_rt is set
# (sendto too: it is expected there, and counting it shows the loop did real work)
TESTS_FW_RT_WRAPS := -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free,--wrap=printf,--wrap=fprintf \
            -Wl,--wrap=puts,--wrap=fputs,--wrap=fwrite,--wrap=pthread_mutex_lock,--wrap=lcm_publish \
            -Wl,--wrap=sendto
$(B)/test/bin/test_rt_path: $(call tobjs,tests/firmware/test_rt_path.c) $(FW_CORE_TOBJS) $(HAL_TOBJS) $(LCM_TOBJS)
	@mkdir -p $(@D)
	$(CC) $(SAN) -pthread -o $@ $^ $(PKG_LIBS) $(FW_LIBS) -lcmocka -lm $(TESTS_FW_RT_WRAPS)

TEST_BINS += $(addprefix $(B)/test/bin/,$(TESTS_FW))

# firmware/robot_model.c: config + URDF -> the model (C++: link with $(CXX))
MOD_CFLAGS_tests/firmware += -Ifirmware/model
$(B)/test/bin/test_robot_model: $(call tobjs,tests/firmware/test_robot_model.c firmware/robot_model.c) $(FW_CONFIG_TOBJS) $(MODEL_TOBJS)
	@mkdir -p $(@D)
	$(CXX) $(SAN) -o $@ $^ $(PKG_LIBS) $(MODEL_LIBS) $(FW_LIBS) -lcmocka -lm
TEST_BINS += $(B)/test/bin/test_robot_model
