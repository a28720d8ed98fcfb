/* The host bus wire format: one CAN frame per UDP datagram, a msgpack map with exactly the keys
 * python-can's udp_multicast interface writes (can/interfaces/udp_multicast/utils.py,
 * pack_message): timestamp, arbitration_id, is_extended_id, is_remote_frame, is_error_frame,
 * channel, dlc, data, is_fd, bitrate_switch, error_state_indicator. Hand-written so that the
 * RT path neither allocates nor depends on a library's buffer management; tests check it
 * against libmsgpack and against python-can itself. */
#ifndef ARMCTL_UDPCAN_CODEC_H
#define ARMCTL_UDPCAN_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "bus.h"

#define UDPCAN_MAX_DATAGRAM 512   /* an FD frame with 64 bytes encodes to ~250 bytes */

/* Encodes f (timestamp_s is the frame's time in seconds) into buf; returns the length, or 0
 * when buf is too small. */
size_t udpcan_encode(const bus_frame *f, double timestamp_s, uint8_t *buf, size_t cap);

/* Decodes one datagram. Returns 0, or -1 with *why naming the problem (unknown types, a
 * missing key, a data length that does not fit a CAN frame). Unknown keys are skipped. */
int udpcan_decode(const uint8_t *buf, size_t len, bus_frame *f, double *timestamp_s,
                  const char **why);

#endif
