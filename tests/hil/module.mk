# tests/hil: `make hil` runs the loop on real SocketCAN (vcan0) inside a VM booting Debian's
# stock kernel (HIL_VM=1, default), or on this kernel directly (HIL_VM=0). See tests/hil/hil.sh.
HIL_VM ?= 1

HIL_DECODE_SRCS := tools/hil/armctl-candecode.c
HIL_DECODE_OBJS := $(call objs,$(HIL_DECODE_SRCS))

$(BIN)/armctl-candecode: $(HIL_DECODE_OBJS) $(FW_CONFIG_OBJS) $(HAL_OBJS)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_ALL) -o $@ $^ $(PKG_LIBS) $(FW_LIBS)

ALL_BINS += $(BIN)/armctl-candecode

# like `test`: deps first, so a fresh machine needs nothing but `make hil`
hil: deps
	@$(MAKE) --no-print-directory all
	@HIL_VM=$(HIL_VM) ROBOT=$(ROBOT) tests/hil/hil.sh
