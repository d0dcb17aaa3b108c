/* gaintune — raw wire access to a link, for tools that forward or damage wire units below the
 * message level (the fault relay).
 *
 * A serial or pty link moves bytes (frames as on the wire, 0x00-delimited, not decoded); a CAN
 * link moves one 16-byte struct can_frame per call; LCM and loop links have none. Raw reads
 * bypass the link's decoder and queue; do not mix them with link_recv on one link.
 * Errors as in link.h: the text is in link_last_error().
 */
#ifndef GT_LINK_RAW_H
#define GT_LINK_RAW_H

#include "link.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum link_raw_unit {
    LINK_RAW_NONE = 0,    /* no raw access (LCM, loop) */
    LINK_RAW_BYTES = 1,   /* serial://, pty:// */
    LINK_RAW_FRAMES = 2   /* can://, can+fd://, can+unix://: one struct can_frame (16 bytes) */
} link_raw_unit;

link_raw_unit link_raw_unit_of(const link_t *l);
/* The transport's name for messages: "lcm", "serial", "can" or "loop". */
const char *link_kind(const link_t *l);

/* Waits up to timeout_ms (< 0 forever) and reads: bytes read (> 0; a CAN link reads exactly
 * one frame), 0 when nothing came, -1 when the link failed or has no raw access. */
int link_raw_read(link_t *l, uint8_t *buf, size_t cap, int timeout_ms);
/* Writes buf (a CAN link: exactly one frame). GT_OK when handed to the OS or dropped for want
 * of a peer (pty://, can+unix listen, counted as tx_dropped). */
GT_NODISCARD gt_status link_raw_write(link_t *l, const uint8_t *buf, size_t len);

#ifdef __cplusplus
}
#endif
#endif
