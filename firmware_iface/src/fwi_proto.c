/* fwi_proto — see fwi_proto.h. */
#include "fwi_proto.h"

#include <string.h>

const char *fwi_strerror(int status)
{
    switch (status) {
    case FWI_OK: return "ok";
    case FWI_E_ARG: return "invalid argument";
    case FWI_E_CAPACITY: return "buffer too small";
    case FWI_E_CRC: return "check failed (CRC or tag)";
    case FWI_E_OVERSIZE: return "frame or message too large";
    case FWI_E_FRAMING: return "malformed framing";
    case FWI_E_TRUNCATED: return "too short";
    case FWI_E_TYPE: return "unknown message type";
    case FWI_E_DECODE: return "LCM fingerprint or length mismatch";
    case FWI_E_SEQUENCE: return "ISO-TP sequence error (lost, duplicated or reordered frame)";
    case FWI_E_TIMEOUT: return "timeout";
    case FWI_E_STATE: return "call out of order";
    case FWI_E_NOT_MINE: return "message for another rig or of a type this side does not take";
    case FWI_E_MODULE: return "unexpected device module id";
    case FWI_E_AUTH: return "authentication tag missing or wrong";
    case FWI_E_STALE: return "stale sequence number (replay)";
    case FWI_E_SESSION: return "signed under another session";
    default: return "unknown fwi status";
    }
}

static const char *const channels[] = {
    NULL, "GT_GAINS", "GT_ACK", "GT_REPORT", "GT_RIG_STATE", "GT_RIG_STATUS", "GT_HOST_HEARTBEAT",
    "GT_TUNER_STATUS", "GT_EXCITE",
};
static const char *const names[] = {
    "unknown", "gains", "ack", "report", "rig_state", "rig_status", "host_heartbeat",
    "tuner_status", "excite",
};

const char *fwi_channel(int type)
{
    return (type >= FWI_MSG_TYPE_MIN && type <= FWI_MSG_TYPE_MAX) ? channels[type] : NULL;
}

int fwi_type_of_channel(const char *channel)
{
    if (channel)
        for (int t = FWI_MSG_TYPE_MIN; t <= FWI_MSG_TYPE_MAX; t++)
            if (strcmp(channel, channels[t]) == 0) return t;
    return FWI_E_TYPE;
}

const char *fwi_type_name(int type)
{
    return (type >= FWI_MSG_TYPE_MIN && type <= FWI_MSG_TYPE_MAX) ? names[type] : names[0];
}

const char *fwi_reason_str(int reason)
{
    switch (reason) {
    case FWI_REASON_NONE: return "none";
    case FWI_REASON_DECODE: return "request not decodable";
    case FWI_REASON_WRONG_RIG: return "request for another rig";
    case FWI_REASON_AUTH_MISSING: return "authentication tag missing";
    case FWI_REASON_AUTH_BAD: return "authentication tag does not verify";
    case FWI_REASON_STALE_SEQ: return "stale sequence number (replay)";
    case FWI_REASON_BUSY: return "episode in progress";
    case FWI_REASON_NO_HEARTBEAT: return "no live host heartbeat";
    case FWI_REASON_DIMENSION: return "wrong dimensions or non-zero unused entries";
    case FWI_REASON_NOT_FINITE: return "NaN or infinity in K, x0 or an excitation field";
    case FWI_REASON_GAIN_BOUND: return "gain entry above the absolute bound";
    case FWI_REASON_X0_LIMIT: return "initial state outside the state limits";
    case FWI_REASON_HORIZON: return "horizon out of range";
    case FWI_REASON_STATE_LIMIT: return "state limit exceeded";
    case FWI_REASON_WATCHDOG: return "host heartbeat timed out";
    case FWI_REASON_HOMING_TIMEOUT: return "homing timed out";
    case FWI_REASON_HOMING_FAILED: return "homing failed";
    case FWI_REASON_BAD_MEASUREMENT: return "non-finite measurement";
    case FWI_REASON_SIGNAL: return "unknown excitation signal or its parameters out of range";
    case FWI_REASON_AMPLITUDE: return "excitation amplitude negative or above the input range";
    case FWI_REASON_LIMITS: return "experiment state limit not positive";
    case FWI_REASON_AMP_FAULT: return "amplifier fault";
    case FWI_REASON_STALL_DETECTED: return "stall detected";
    case FWI_REASON_STALL_ERROR: return "stall error";
    case FWI_REASON_COST_BUDGET: return "cost budget passed";
    default: return "unknown reason";
    }
}

const char *fwi_mode_str(int mode)
{
    switch (mode) {
    case FWI_MODE_IDLE: return "idle";
    case FWI_MODE_HOMING: return "homing";
    case FWI_MODE_RUNNING: return "running";
    case FWI_MODE_SAFE: return "safe";
    case FWI_MODE_EXCITING: return "exciting";
    default: return "unknown";
    }
}

/* Nibble table: 64 bytes of flash instead of 1 kB, 2 lookups per byte. */
static const uint32_t crc_nib[16] = {
    0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
    0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
    0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu,
};

uint32_t fwi_crc32(uint32_t crc, const void *data, size_t len)
{
    const uint8_t *p = (const uint8_t *)data;
    crc = ~crc;
    while (len--) {
        crc ^= *p++;
        crc = (crc >> 4) ^ crc_nib[crc & 0x0Fu];
        crc = (crc >> 4) ^ crc_nib[crc & 0x0Fu];
    }
    return ~crc;
}

int fwi_packet_build(uint8_t type, const uint8_t *payload, size_t len, uint8_t *buf, size_t cap)
{
    if (!buf || (!payload && len) || len > FWI_PAYLOAD_MAX) return FWI_E_ARG;
    if (cap < len + FWI_PACKET_OVERHEAD) return FWI_E_CAPACITY;
    buf[0] = type;
    if (len) memcpy(buf + 1, payload, len);
    uint32_t c = fwi_crc32(0, buf, len + 1);
    buf[len + 1] = (uint8_t)(c >> 24);
    buf[len + 2] = (uint8_t)(c >> 16);
    buf[len + 3] = (uint8_t)(c >> 8);
    buf[len + 4] = (uint8_t)c;
    return (int)(len + FWI_PACKET_OVERHEAD);
}

int fwi_packet_check(const uint8_t *pkt, size_t n, uint8_t *type, const uint8_t **payload,
                     size_t *len)
{
    if (!pkt || n < FWI_PACKET_OVERHEAD) return FWI_E_TRUNCATED;
    uint32_t c = fwi_crc32(0, pkt, n - 4);
    uint32_t w = ((uint32_t)pkt[n - 4] << 24) | ((uint32_t)pkt[n - 3] << 16) |
                 ((uint32_t)pkt[n - 2] << 8) | (uint32_t)pkt[n - 1];
    if (c != w) return FWI_E_CRC;
    if (type) *type = pkt[0];
    if (payload) *payload = pkt + 1;
    if (len) *len = n - FWI_PACKET_OVERHEAD;
    return FWI_OK;
}

/* Encoded sizes of the fixed-size types (fingerprint included); fwi_proto_test checks them
 * against the generated *_encoded_size() so a changed .lcm cannot leave them stale. A table
 * instead of calling the generated functions keeps 2 kB of zeroed structs out of flash. */
static const int msg_sizes[FWI_MSG_TYPE_MAX + 1] = {0, 561, 74, 201, 212, 205, 101, 1504, 718};

int fwi_msg_size(int type)
{
    return (type >= FWI_MSG_TYPE_MIN && type <= FWI_MSG_TYPE_MAX) ? msg_sizes[type] : FWI_E_TYPE;
}

int fwi_msg_encode(int type, const void *msg, uint8_t *buf, size_t cap)
{
    if (!msg || !buf) return FWI_E_ARG;
    int need = fwi_msg_size(type);
    if (need < 0) return need;
    if (cap < (size_t)need) return FWI_E_CAPACITY;
    int max = cap > (size_t)FWI_PAYLOAD_MAX ? FWI_PAYLOAD_MAX : (int)cap;
    int n;
    switch (type) {
    case FWI_MSG_GAINS: n = gtmsg_gains_t_encode(buf, 0, max, msg); break;
    case FWI_MSG_ACK: n = gtmsg_ack_t_encode(buf, 0, max, msg); break;
    case FWI_MSG_REPORT: n = gtmsg_report_t_encode(buf, 0, max, msg); break;
    case FWI_MSG_RIG_STATE: n = gtmsg_rig_state_t_encode(buf, 0, max, msg); break;
    case FWI_MSG_RIG_STATUS: n = gtmsg_rig_status_t_encode(buf, 0, max, msg); break;
    case FWI_MSG_HOST_HEARTBEAT: n = gtmsg_host_heartbeat_t_encode(buf, 0, max, msg); break;
    case FWI_MSG_EXCITE: n = gtmsg_excite_t_encode(buf, 0, max, msg); break;
    default: n = gtmsg_tuner_status_t_encode(buf, 0, max, msg); break;
    }
    return n == need ? n : FWI_E_CAPACITY;
}

/* A boolean is one byte 0x00 or 0x01 (PROTOCOL.md §1); lcm-gen keeps any other byte as is. */
static int is_bool(int8_t b) { return b == 0 || b == 1; }

static int bools_ok(int type, const void *msg)
{
    switch (type) {
    case FWI_MSG_GAINS: return is_bool(((const gtmsg_gains_t *)msg)->auth);
    case FWI_MSG_ACK: {
        const gtmsg_ack_t *a = (const gtmsg_ack_t *)msg;
        return is_bool(a->accepted) && is_bool(a->auth);
    }
    case FWI_MSG_REPORT: return is_bool(((const gtmsg_report_t *)msg)->auth);
    case FWI_MSG_RIG_STATUS: return is_bool(((const gtmsg_rig_status_t *)msg)->auth);
    case FWI_MSG_HOST_HEARTBEAT: return is_bool(((const gtmsg_host_heartbeat_t *)msg)->auth);
    case FWI_MSG_EXCITE: {
        const gtmsg_excite_t *x = (const gtmsg_excite_t *)msg;
        return is_bool(x->has_gain) && is_bool(x->auth);
    }
    default: return 1;
    }
}

int fwi_msg_decode(int type, const uint8_t *payload, size_t len, void *msg)
{
    if (!payload || !msg) return FWI_E_ARG;
    int need = fwi_msg_size(type);
    if (need < 0) return need;
    if (len != (size_t)need) return FWI_E_DECODE;
    int n;
    switch (type) {
    case FWI_MSG_GAINS: n = gtmsg_gains_t_decode(payload, 0, need, msg); break;
    case FWI_MSG_ACK: n = gtmsg_ack_t_decode(payload, 0, need, msg); break;
    case FWI_MSG_REPORT: n = gtmsg_report_t_decode(payload, 0, need, msg); break;
    case FWI_MSG_RIG_STATE: n = gtmsg_rig_state_t_decode(payload, 0, need, msg); break;
    case FWI_MSG_RIG_STATUS: n = gtmsg_rig_status_t_decode(payload, 0, need, msg); break;
    case FWI_MSG_HOST_HEARTBEAT: n = gtmsg_host_heartbeat_t_decode(payload, 0, need, msg); break;
    case FWI_MSG_EXCITE: n = gtmsg_excite_t_decode(payload, 0, need, msg); break;
    default: n = gtmsg_tuner_status_t_decode(payload, 0, need, msg); break;
    }
    if (n != need) return FWI_E_DECODE;
    return bools_ok(type, msg) ? FWI_OK : FWI_E_DECODE;
}
