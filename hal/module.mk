# hal/: bus (socketcan, udp), drive protocol codecs. A plain static set of objects.
HAL_SRCS  := hal/rt.c hal/bus.c hal/bus_udp.c hal/bus_socketcan.c hal/udpcan_codec.c hal/mit.c
HAL_OBJS  := $(call objs,$(HAL_SRCS))
HAL_TOBJS := $(call tobjs,$(HAL_SRCS))
