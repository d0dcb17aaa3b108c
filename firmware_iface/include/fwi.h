/* fwi — umbrella header of firmware_iface: the gaintune wire protocol, its codecs and the
 * controller-side state machine. Portable C99, no allocation, no OS calls. */
#ifndef FWI_H
#define FWI_H
#include "fwi_proto.h"
#include "fwi_frame.h"
#include "fwi_isotp.h"
#include "fwi_hmac.h"
#include "fwi_auth.h"
#include "fwi_ctrl.h"
#include "fwi_home.h"
#include "fwi_qube.h"
#include "fwi_est.h"
#endif
