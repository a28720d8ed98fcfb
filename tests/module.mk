# tests/: the runner (tests/run.sh) runs every build/test/bin/test_* binary (CMocka, built under
# ASan/UBSan by the module.mk of each tests/<folder>), then the closed-loop test.
TEST_LDLIBS := -lcmocka -lm
