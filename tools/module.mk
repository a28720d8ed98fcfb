# tools/: armctl-cmd (C) and the Python tools. The Python ones run from the repo with the
# project's .venv and the generated bindings; build/bin gets a small launcher for each.
ALL_BINS += $(BIN)/armctl-cmd
$(BIN)/armctl-cmd: $(call objs,tools/armctl_cmd.c) $(LCM_OBJS) $(FW_CONFIG_OBJS) $(HAL_OBJS)
	@mkdir -p $(@D)
	$(CC) -pthread -o $@ $^ $(PKG_LIBS) $(FW_LIBS)

PY_TOOLS := armctl-top armctl-report
ALL_BINS += $(addprefix $(BIN)/,$(PY_TOOLS)) $(BIN)/armctl-spy
$(addprefix $(BIN)/,$(PY_TOOLS)): $(BIN)/%: tools/%.py
	@mkdir -p $(@D)
	@printf '#!/bin/sh\n# launcher: the project venv + generated LCM bindings\ntop="$$(cd "$$(dirname "$$0")/../.." && pwd)"\nPYTHONPATH="$$top/build/gen/python$${PYTHONPATH:+:$$PYTHONPATH}" exec "$$top/.venv/bin/python" "$$top/$<" "$$@"\n' > $@
	@chmod +x $@

# lcm-spy with our types on the class path. Debian's /usr/bin/lcm-spy passes -Xincgc, which
# Java 9+ refuses, so this starts lcm.spy.Spy itself (it finds types on java.class.path).
$(BIN)/armctl-spy: $(LCM_JAR)
	@mkdir -p $(@D)
	@printf '#!/bin/sh\n# lcm-spy with armctl types; args go to lcm-spy (e.g. --lcm-url=URL)\ntop="$$(cd "$$(dirname "$$0")/../.." && pwd)"\nexec java -Djava.net.preferIPv4Stack=true -Xmx128m -cp "/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$$top/$(LCM_JAR)" lcm.spy.Spy "$$@"\n' > $@
	@chmod +x $@
