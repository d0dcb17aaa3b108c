/* gaintune — protocol channels: names, directions and type bytes come from firmware_iface. */
#include <string.h>

#include "fwi_proto.h"
#include "link_internal.h"

link_dir link_channel_dir(const char *channel) {
    switch (channel ? fwi_type_of_channel(channel) : -1) {
    case FWI_MSG_GAINS:
    case FWI_MSG_HOST_HEARTBEAT:
    case FWI_MSG_EXCITE: return LINK_DIR_TO_RIG;
    case FWI_MSG_ACK:
    case FWI_MSG_REPORT:
    case FWI_MSG_RIG_STATE:
    case FWI_MSG_RIG_STATUS: return LINK_DIR_TO_HOST;
    default: return LINK_DIR_UNKNOWN;  /* tuner status and foreign channels */
    }
}

int link_channel_type(const char *channel) {
    int t = fwi_type_of_channel(channel);
    return t < 0 ? 0 : t;
}

const char *link_type_channel(int type) { return fwi_channel(type); }
