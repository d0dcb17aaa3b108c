/* config_rigs — see config_rigs.h. */
#include "config_rigs.h"

#include <stdio.h>
#include <string.h>

#include "config_key.h"

int config_key_dir_load(config *c, char *why, size_t cap) {
    if (c->key_file[0]) {
        snprintf(why, cap, "and key_file: set one of them");
        return -1;
    }
    if (config_key_dir_read(c->key_dir, c->rig_ids, c->n_rigs, c->rig_keys, c->rig_key_lens, why, cap))
        return -1;
    memcpy(c->key, c->rig_keys[0], sizeof c->key);
    c->key_len = c->rig_key_lens[0];
    if (snprintf(c->key_file, sizeof c->key_file, "%s/rig%u.key", c->key_dir, c->rig_ids[0]) >=
        (int)sizeof c->key_file)
        snprintf(c->key_file, sizeof c->key_file, "[rig] key_dir");
    return 0;
}

void config_rig_links_first(config *c) {
    if (!c->rig_links[0]) return;
    const char *w = c->rig_links + strspn(c->rig_links, " \t,");
    snprintf(c->link, sizeof c->link, "%.*s", (int)strcspn(w, " \t,"), w);
}
