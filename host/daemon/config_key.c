/* config_key — see config_key.h. */
#include "config_key.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "fwi_auth.h"

int config_key_read(const char *path, uint8_t key[64], size_t *key_len, char *why, size_t cap) {
    struct stat st;
    if (stat(path, &st) != 0) {
        snprintf(why, cap, "%s: %s", path, strerror(errno));
        return -1;
    }
    if (!S_ISREG(st.st_mode)) {
        snprintf(why, cap, "%s is not a regular file", path);
        return -1;
    }
    if (st.st_mode & 077) {
        snprintf(why, cap, "%s is readable or writable by group or others (mode %04o): refusing "
                 "it; chmod 600 %s", path, (unsigned)(st.st_mode & 07777), path);
        return -1;
    }
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(why, cap, "%s: %s", path, strerror(errno));
        return -1;
    }
    char text[512];
    size_t n = fread(text, 1, sizeof text, f);
    fclose(f);
    int rc = 0;
    if (n == sizeof text || fwi_key_parse_hex(text, n, key, key_len) != FWI_OK) {
        snprintf(why, cap, "%s is malformed: it must hold 1..64 bytes as hex digits (e.g. from "
                 "`head -c 32 /dev/urandom | xxd -p -c 64`)", path);
        *key_len = 0;
        rc = -1;
    }
    memset(text, 0, sizeof text);
    return rc;
}
