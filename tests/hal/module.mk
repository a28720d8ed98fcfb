# tests/hal: CMocka tests of hal/ (MIT codec, udpcan codec, the udp bus), ASan/UBSan.
# ARMCTL_SRC_DIR lets a test find the repo (python-can in .venv) from any working directory.
MOD_CFLAGS_tests/hal := -DARMCTL_SRC_DIR='"$(CURDIR)"'

TESTS_HAL := test_mit test_udpcan test_bus_udp test_rt

$(B)/test/bin/test_mit: $(call tobjs,tests/hal/test_mit.c) $(HAL_TOBJS)
	@mkdir -p $(@D)
	$(CC) $(SAN) -o $@ $^ $(PKG_LIBS) $(FW_LIBS) -lcmocka -lm

# msgpack-c (-lmsgpackc, in PKG_LIBS) is the independent reference for the hand-written codec
$(B)/test/bin/test_udpcan: $(call tobjs,tests/hal/test_udpcan.c) $(HAL_TOBJS)
	@mkdir -p $(@D)
	$(CC) $(SAN) -o $@ $^ $(PKG_LIBS) $(FW_LIBS) -lmsgpackc -lcmocka -lm

$(B)/test/bin/test_bus_udp: $(call tobjs,tests/hal/test_bus_udp.c) $(HAL_TOBJS)
	@mkdir -p $(@D)
	$(CC) $(SAN) -o $@ $^ $(PKG_LIBS) $(FW_LIBS) -lcmocka -lm

$(B)/test/bin/test_rt: $(call tobjs,tests/hal/test_rt.c hal/rt.c)
	@mkdir -p $(@D)
	$(CC) $(SAN) -pthread -o $@ $^ -lcmocka -lm

TEST_BINS += $(addprefix $(B)/test/bin/,$(TESTS_HAL))
