/* gaintune-rig's sender (prefix rig_tx_): the controller's messages go to the link from a
 * thread of their own, so a link that waits (a pty or serial host that stops reading makes each
 * send wait up to 20 ms before dropping, host/link) never stalls the control loop.
 * rig_tx_put copies a message into a fixed ring (RIG_TX_RING messages, no allocation after
 * create) and returns at once; when the ring is full the message is dropped and counted (the
 * controller repeats its reports; rig_state is a stream). The sender thread drains the ring in
 * order with link_send. The link is shared with the loop's receive path under a mutex: the
 * loop polls with rig_tx_try_lock / rig_tx_unlock and skips a tick's poll when the sender holds
 * the link (messages wait in the link and the kernel).
 * In synchronous mode (a simulated device running episodes faster than real time) rig_tx_put
 * sends at once on the caller's thread: nothing is dropped and the stream keeps its order with
 * the plant's time. */
#ifndef GT_RIG_TX_H
#define GT_RIG_TX_H

#include <stddef.h>
#include <stdint.h>

#include "fwi_proto.h"
#include "link/link.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RIG_TX_RING 256
#define RIG_TX_MSG_MAX FWI_RIG_TX_PAYLOAD_MAX /* the largest message a controller sends */

typedef struct rig_tx rig_tx;

/* async = 1: the sender thread; 0: synchronous. NULL if the thread cannot start. */
rig_tx *rig_tx_create(link_t *l, int async);
/* 0 queued (or sent), -1 dropped (ring full, too large) or, synchronously, the send failed. */
int rig_tx_put(rig_tx *t, uint8_t type, const uint8_t *payload, size_t len);
/* 1 when the caller holds the link (then rig_tx_unlock), 0 when the sender has it. */
int rig_tx_try_lock(rig_tx *t);
void rig_tx_unlock(rig_tx *t);
/* Waits until the ring is empty (at most timeout_ms), then stops the thread and frees. */
void rig_tx_destroy(rig_tx *t, int timeout_ms);
uint64_t rig_tx_dropped(const rig_tx *t);
uint64_t rig_tx_send_errors(const rig_tx *t);

#ifdef __cplusplus
}
#endif
#endif
