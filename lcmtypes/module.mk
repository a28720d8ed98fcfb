# LCM message definitions -> C, Java (jar for lcm-spy) and Python bindings, all in build/gen.
LCM_DEFS     := $(wildcard lcmtypes/*.lcm)
LCM_NAMES    := $(patsubst lcmtypes/%.lcm,%,$(LCM_DEFS))
LCM_C_SRCS   := $(patsubst %,$(GEN)/c/armctl_%.c,$(LCM_NAMES))
LCM_C_HDRS   := $(patsubst %,$(GEN)/c/armctl_%.h,$(LCM_NAMES))
LCM_JAR      := $(B)/share/armctl_lcmtypes.jar
LCM_PY_STAMP := $(GEN)/python/armctl/.stamp
LCM_JAVA_CP  := /usr/share/java/lcm.jar

$(GEN)/c/armctl_%.c $(GEN)/c/armctl_%.h: lcmtypes/%.lcm
	@mkdir -p $(GEN)/c
	lcm-gen -c --c-cpath $(GEN)/c --c-hpath $(GEN)/c $<

$(LCM_PY_STAMP): $(LCM_DEFS)
	@mkdir -p $(GEN)/python
	lcm-gen -p --ppath $(GEN)/python $(LCM_DEFS)
	@touch $@

$(LCM_JAR): $(LCM_DEFS)
	@rm -rf $(GEN)/java $(GEN)/java-classes && mkdir -p $(GEN)/java $(GEN)/java-classes $(@D)
	lcm-gen -j --jpath $(GEN)/java $(LCM_DEFS)
	javac -nowarn -source 8 -target 8 -cp $(LCM_JAVA_CP) -d $(GEN)/java-classes $$(find $(GEN)/java -name '*.java') 2>&1 | grep -v 'warning: \[options\]' || true
	jar cf $@ -C $(GEN)/java-classes .

# the generated C compiles without our -Wpedantic strictness
$(OBJ)/$(GEN)/c/%.o: $(GEN)/c/%.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS_ALL) -std=gnu11 -O2 -g $(PKG_CFLAGS) -c $< -o $@
$(TOBJ)/$(GEN)/c/%.o: $(GEN)/c/%.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS_ALL) -std=gnu11 -O1 -g $(SAN) $(PKG_CFLAGS) -c $< -o $@

LCM_OBJS  := $(call objs,$(LCM_C_SRCS))
LCM_TOBJS := $(call tobjs,$(LCM_C_SRCS))
