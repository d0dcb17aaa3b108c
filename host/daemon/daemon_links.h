/* The links of a several-rig session: [rig] rig_links names one link URL per rig id (in the
 * order of rig_ids; rigs may share one), or, when empty, every rig is on [rig] link. Each
 * distinct URL is opened once (host role); receiving polls all of them. With several links, one
 * that fails is marked dead (the session goes on on the others) and may be opened again. Fixed storage (at most
 * GT_MAX_PENDING links), one set per process; not thread-safe.
 * Errors: -1 with err naming the config key or the URL. */
#ifndef GT_HOST_DAEMON_LINKS_H
#define GT_HOST_DAEMON_LINKS_H

#include <stddef.h>

#include "config.h"
#include "link/link.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Opens the links of c; rig_link[i] = the link index of rig_ids[i]. 0 or -1. */
int links_open(const config *c, int *rig_link, char *err, size_t errcap);
int links_count(void);
link_t *links_get(int i);
/* One message from any link into m: 1 (*from = its link index), 0 (none within wait_ms), 2
 * (link *from failed: err has its text; it is dead, not polled, until links_reopen), -1 (the
 * only link failed: err has its text). */
int links_recv(link_msg *m, int wait_ms, int *from, char *err, size_t errcap);
int links_dead(int i);
void links_mark_dead(int i);
/* A dead link opened again (the same URL): 0 (or not dead), -1 with err. Its link_t changes. */
int links_reopen(int i, char *err, size_t errcap);
/* "URL" with one link, "N links (URL1, URL2 ...)" with several. */
const char *links_describe(char *buf, size_t cap);
void links_close(void);
/* The end of a session whose owner closes link 0 itself: closes the others, forgets all. */
void links_release(void);

#ifdef __cplusplus
}
#endif
#endif
