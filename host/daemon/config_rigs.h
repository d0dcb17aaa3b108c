/* The config keys of several rigs that need more than parsing: [rig] key_dir (a key per rig id,
 * read with config_key_dir_read) and [rig] rig_links (one link URL per rig id; [rig] link is
 * its first). Called by config.c's validation, after rig_ids is final. */
#ifndef GT_HOST_CONFIG_RIGS_H
#define GT_HOST_CONFIG_RIGS_H

#include <stddef.h>

#include "config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* With c->key_dir set: refuses key_file beside it, reads DIR/rig<ID>.key for every rig id into
 * c->rig_keys / rig_key_lens, and makes the first the session's key (key, key_len; key_file
 * names its file). 0, or -1 with `why` saying what is wrong (without the "[rig] key_dir"). */
int config_key_dir_load(config *c, char *why, size_t cap);

/* With c->rig_links set: c->link becomes its first URL. */
void config_rig_links_first(config *c);

#ifdef __cplusplus
}
#endif
#endif
