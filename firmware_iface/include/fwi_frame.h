/* fwi_frame — serial framing: COBS(packet) followed by one 0x00 delimiter.
 *
 *     frame = COBS( type | LCM payload | CRC-32/IEEE(type|payload), MSB first ) 0x00
 *
 * COBS (Cheshire & Baker 1999) removes every 0x00 from the packet, so 0x00 only ever marks a
 * frame end. The encoder writes no leading delimiter; a sender may write extra 0x00 bytes at any
 * time (e.g. on opening a port) to flush a receiver: empty frames are skipped silently.
 *
 * Receiver rules (PROTOCOL.md §3): bytes may arrive in any chunking. A frame is delivered only
 * when its delimiter arrived, its COBS is well-formed, it holds >= 5 decoded bytes and its CRC
 * matches. On an error the decoder reports it once and discards bytes up to and including the
 * next 0x00 (resynchronisation), so one corrupted frame costs exactly that frame. A frame whose
 * decoded size would exceed the receive buffer is reported as FWI_E_OVERSIZE as soon as it
 * overflows and is discarded up to its delimiter.
 *
 * Portable C99, no allocation. A decoder object is used by one thread at a time.
 */
#ifndef FWI_FRAME_H
#define FWI_FRAME_H

#include <stddef.h>
#include <stdint.h>

#include "fwi_proto.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Worst-case encoded frame size (COBS overhead + delimiter) for an LCM payload of n bytes. */
#define FWI_FRAME_ENCODED_MAX(n) \
    ((size_t)(n) + FWI_PACKET_OVERHEAD + ((size_t)(n) + FWI_PACKET_OVERHEAD) / 254u + 2u)
/* Largest frame on the wire for any message / for a rig's messages. */
#define FWI_FRAME_MAX FWI_FRAME_ENCODED_MAX(FWI_PAYLOAD_MAX)
#define FWI_RIG_FRAME_MAX FWI_FRAME_ENCODED_MAX(FWI_RIG_PAYLOAD_MAX)

/* Encodes one frame (packet + COBS + 0x00) into buf. Returns bytes written or FWI_E_ARG /
 * FWI_E_CAPACITY (buf needs FWI_FRAME_ENCODED_MAX(len)). payload and buf must not overlap. */
FWI_NODISCARD int fwi_frame_encode(uint8_t type, const uint8_t *payload, size_t len, uint8_t *buf,
                                   size_t cap);

/* Incremental decoder. Fields are private; the caller owns the object and the buffer.
 * The buffer holds the decoded packet; cap >= FWI_RIG_PACKET_MAX for a rig,
 * FWI_PACKET_MAX for a host that takes every type. */
typedef struct fwi_frame_decoder {
    uint8_t *buf;       /* caller's buffer, cap bytes */
    size_t cap;
    size_t len;         /* decoded bytes of the current frame */
    uint8_t left;       /* data bytes still to come in the current COBS block (0 = expect code) */
    uint8_t block_max;  /* the current block's code was 0xFF (no implied zero after it) */
    uint8_t pending_zero; /* a block ended: a 0x00 follows unless the frame ends here */
    uint8_t in_frame;   /* a code byte of the current frame has been seen */
    uint8_t discarding; /* 1 after an error: skip to the next 0x00 */
    uint32_t n_frames;  /* frames delivered */
    uint32_t n_errors;  /* frames rejected (any error) */
} fwi_frame_decoder;

/* Result of one decode call. status is:
 *   FWI_FRAME_NEED_MORE (1): all n input bytes consumed, no complete frame yet;
 *   FWI_OK (0): a good frame ended at in[consumed-1]; type/payload/len describe it (payload
 *     points into the decoder's buffer, valid until the next decode call; payload - 1 is the
 *     type byte; fwi_ctrl_on_message(ctrl, type, payload, len, now) takes them as they are);
 *   a negative fwi_status (FWI_E_CRC, FWI_E_FRAMING, FWI_E_TRUNCATED, FWI_E_OVERSIZE): the
 *     current frame was rejected at in[consumed-1]; the decoder resynchronises by itself.
 * Call again with in + consumed, n - consumed until consumed == n. */
#define FWI_FRAME_NEED_MORE 1
typedef struct fwi_frame_result {
    size_t consumed;
    int status;
    uint8_t type;
    const uint8_t *payload;
    size_t len;
} fwi_frame_result;

/* Initialises a decoder over buf[0..cap). FWI_E_ARG if buf is NULL or cap < 5. */
FWI_NODISCARD int fwi_frame_decoder_init(fwi_frame_decoder *d, uint8_t *buf, size_t cap);
/* Drops a partial frame (e.g. after a port reopen). */
void fwi_frame_decoder_reset(fwi_frame_decoder *d);
/* Feeds n bytes (n may be 0; in may be NULL only if n == 0). */
fwi_frame_result fwi_frame_decode(fwi_frame_decoder *d, const uint8_t *in, size_t n);

#ifdef __cplusplus
}
#endif
#endif
