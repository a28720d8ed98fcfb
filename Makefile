# armctl: one non-recursive build. Each folder adds its targets in a module.mk.
#   make          build controller, plant, tools and LCM bindings into build/
#   make deps     install what is missing (Debian packages, .venv)
#   make demo     deps + build + controller, plant and monitor for DEMO_SECONDS
#   make test     deps + build + unit tests (ASan/UBSan) + closed-loop test
#   make bench    benchmarks (tables with medians and ratios)
#   make hil      the loop on real SocketCAN (vcan) inside a VM

.DEFAULT_GOAL := all
SHELL := /bin/bash

B      := build
BIN    := $(B)/bin
OBJ    := $(B)/obj
TOBJ   := $(B)/tobj
GEN    := $(B)/gen

CC     ?= gcc
CXX    ?= g++
PKGS_C := lcm libcyaml msgpack
WARN   := -Wall -Wextra -Wpedantic -Werror
CPPFLAGS_ALL := -D_GNU_SOURCE -Ihal -Ifirmware -I$(GEN)/c
CFLAGS_ALL   := -std=c11 $(WARN) -Wdouble-promotion -O2 -g -pthread
CXXFLAGS_ALL := -std=c++17 $(WARN) -O2 -g -pthread
PKG_CFLAGS = $(shell pkg-config --cflags $(PKGS_C) 2>/dev/null || echo PKG_CONFIG_FAILED)
PKG_LIBS   = $(shell pkg-config --libs $(PKGS_C) 2>/dev/null || echo PKG_CONFIG_FAILED)
# a missing .pc would silently drop every flag: say which package is missing instead
ifneq ($(filter deps clean,$(MAKECMDGOALS)),$(MAKECMDGOALS))
ifneq ($(shell pkg-config --exists $(PKGS_C) 2>/dev/null && echo ok),ok)
$(warning pkg-config cannot find one of: $(PKGS_C) (run make deps); the build will fail)
endif
endif
SAN    := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all

ROBOT ?= robots/two_link_planar
LAW   ?=
DEMO_SECONDS ?= 10

# objects of a module: $(call objs,<sources>) -> build/obj/<path>.o
objs  = $(patsubst %.c,$(OBJ)/%.o,$(filter %.c,$(1))) $(patsubst %.cpp,$(OBJ)/%.o,$(filter %.cpp,$(1)))
tobjs = $(patsubst %.c,$(TOBJ)/%.o,$(filter %.c,$(1))) $(patsubst %.cpp,$(TOBJ)/%.o,$(filter %.cpp,$(1)))

ALL_BINS :=
TEST_BINS :=

include lcmtypes/module.mk
include hal/module.mk
include firmware/model/module.mk
include firmware/module.mk
# further modules (sim, tools, tests, tests/hil, bench ...) add themselves here
include $(sort $(filter-out lcmtypes/module.mk hal/module.mk firmware/model/module.mk firmware/module.mk,$(wildcard */module.mk */*/module.mk)))

$(OBJ)/%.o: %.c | $(LCM_C_HDRS)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) $(PKG_CFLAGS) $(MOD_CFLAGS_$(<D)) -MMD -MP -c $< -o $@

$(OBJ)/%.o: %.cpp | $(LCM_C_HDRS)
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS_ALL) $(CXXFLAGS_ALL) $(PKG_CFLAGS) $(MOD_CXXFLAGS_$(<D)) -MMD -MP -c $< -o $@

$(TOBJ)/%.o: %.c | $(LCM_C_HDRS)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS_ALL) -Itests $(CFLAGS_ALL) -O1 $(SAN) $(PKG_CFLAGS) $(MOD_CFLAGS_$(<D)) -MMD -MP -c $< -o $@

$(TOBJ)/%.o: %.cpp | $(LCM_C_HDRS)
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS_ALL) -Itests $(CXXFLAGS_ALL) -O1 $(SAN) $(PKG_CFLAGS) $(MOD_CXXFLAGS_$(<D)) -MMD -MP -c $< -o $@

.SECONDARY:
.PHONY: all deps demo test unit closed-loop bench hil clean
all: $(ALL_BINS) $(LCM_JAR) $(LCM_PY_STAMP)

deps:
	@tools/install-deps.sh

demo: deps
	@$(MAKE) --no-print-directory all
	@ROBOT=$(ROBOT) LAW=$(LAW) DEMO_SECONDS=$(DEMO_SECONDS) tools/demo.sh

test: deps
	@$(MAKE) --no-print-directory all $(TEST_BINS)
	@tests/run.sh

unit: all $(TEST_BINS)
	@tests/run.sh unit

closed-loop: all
	@tests/run.sh closed-loop

clean:
	rm -rf $(B)

-include $(shell find $(OBJ) $(TOBJ) -type f -name '*.d' 2>/dev/null)
