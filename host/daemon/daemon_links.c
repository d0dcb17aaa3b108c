/* daemon_links — see daemon_links.h. */
#include "daemon_links.h"

#include <poll.h>
#include <stdio.h>
#include <string.h>

static struct {
    link_t *lk[GT_MAX_PENDING];
    char url[GT_MAX_PENDING][CONFIG_STR_MAX];
    int dead[GT_MAX_PENDING];       /* failed for good: not polled until reopened */
    int n;
    int next;                       /* the link to look at first (round robin: none starves) */
} L;

/* The i-th blank- or comma-separated word of s into out; 0, or -1 when there is none. */
static int word(const char *s, int i, char *out, size_t cap) {
    for (int k = 0;; ++k) {
        s += strspn(s, " \t,");
        size_t n = strcspn(s, " \t,");
        if (!n) return -1;
        if (k == i) {
            if (n >= cap) return -1;
            memcpy(out, s, n);
            out[n] = 0;
            return 0;
        }
        s += n;
    }
}

static int open_url(const char *url, char *err, size_t errcap) {
    for (int i = 0; i < L.n; ++i)
        if (!strcmp(L.url[i], url)) return i;
    link_settings ls;
    link_settings_default(&ls);
    ls.role = LINK_ROLE_HOST;
    link_error le;
    link_t *lk = link_open_with(url, &ls, &le);
    if (!lk) { snprintf(err, errcap, "%s", le.text); return -1; }
    L.lk[L.n] = lk;
    snprintf(L.url[L.n], sizeof L.url[L.n], "%s", url);
    return L.n++;
}

int links_open(const config *c, int *rig_link, char *err, size_t errcap) {
    memset(&L, 0, sizeof L); /* a previous session's links were handed back (links_release) */
    char extra[CONFIG_STR_MAX];
    if (c->rig_links[0] && word(c->rig_links, c->n_rigs, extra, sizeof extra) == 0) {
        snprintf(err, errcap, "%s: [rig] rig_links has more URLs than rig_ids has ids (%d)", c->path, c->n_rigs);
        return -1;
    }
    for (int i = 0; i < c->n_rigs; ++i) {
        char url[CONFIG_STR_MAX];
        if (!c->rig_links[0]) snprintf(url, sizeof url, "%s", c->link);
        else if (word(c->rig_links, i, url, sizeof url) || !strstr(url, "://")) {
            snprintf(err, errcap, "%s: [rig] rig_links needs one link URL per rig id (%d), in the "
                     "order of rig_ids; entry %d is missing or not a URL", c->path, c->n_rigs, i + 1);
            links_close();
            return -1;
        }
        if ((rig_link[i] = open_url(url, err, errcap)) < 0) { links_close(); return -1; }
    }
    return 0;
}

int links_count(void) { return L.n; }
link_t *links_get(int i) { return i >= 0 && i < L.n ? L.lk[i] : NULL; }

static int recv_now(link_msg *m, int *from, char *err, size_t errcap) {
    for (int k = 0; k < L.n; ++k) {
        int i = (L.next + k) % L.n;
        if (L.dead[i]) continue;
        int r = link_recv(L.lk[i], m, 0);
        if (r < 0) {
            snprintf(err, errcap, "%s", link_last_error(L.lk[i]));
            L.dead[i] = 1;
            *from = i;
            return 2;
        }
        if (r == 1) { *from = i; L.next = (i + 1) % L.n; return 1; }
    }
    return 0;
}

int links_recv(link_msg *m, int wait_ms, int *from, char *err, size_t errcap) {
    if (L.n == 1) { /* one link: its failure ends the session */
        int r = link_recv(L.lk[0], m, wait_ms);
        if (r < 0) snprintf(err, errcap, "%s", link_last_error(L.lk[0]));
        *from = 0;
        return r;
    }
    int r = recv_now(m, from, err, errcap);
    if (r != 0 || wait_ms == 0) return r;
    struct pollfd p[GT_MAX_PENDING];
    int np = 0;
    for (int i = 0; i < L.n; ++i)
        if (!L.dead[i] && link_fd(L.lk[i]) >= 0) p[np++] = (struct pollfd){link_fd(L.lk[i]), POLLIN, 0};
    (void)poll(p, (nfds_t)np, wait_ms); /* EINTR or timeout: look once more either way */
    return recv_now(m, from, err, errcap);
}

const char *links_describe(char *buf, size_t cap) {
    if (L.n == 1) { snprintf(buf, cap, "%s", link_url(L.lk[0])); return buf; }
    size_t n = (size_t)snprintf(buf, cap, "%d links (", L.n);
    for (int i = 0; i < L.n && n < cap; ++i)
        n += (size_t)snprintf(buf + n, cap - n, "%s%s", i ? ", " : "", link_url(L.lk[i]));
    if (n < cap) snprintf(buf + n, cap - n, ")");
    return buf;
}

int links_dead(int i) { return i >= 0 && i < L.n && L.dead[i]; }

void links_mark_dead(int i) {
    if (i >= 0 && i < L.n) L.dead[i] = 1;
}

int links_reopen(int i, char *err, size_t errcap) {
    if (!links_dead(i)) return 0;
    link_settings ls;
    link_settings_default(&ls);
    ls.role = LINK_ROLE_HOST;
    link_error le;
    link_t *lk = link_open_with(L.url[i], &ls, &le);
    if (!lk) { snprintf(err, errcap, "%s", le.text); return -1; }
    link_close(L.lk[i]);
    L.lk[i] = lk;
    L.dead[i] = 0;
    return 0;
}

void links_close(void) {
    for (int i = 0; i < L.n; ++i) link_close(L.lk[i]);
    memset(&L, 0, sizeof L);
}

void links_release(void) {
    for (int i = 1; i < L.n; ++i) link_close(L.lk[i]);
    memset(&L, 0, sizeof L);
}
