/* gaintune — link URL parsing: SCHEME://REST?QUERY, query keys "a=1&b". */
#include <stdio.h>
#include <string.h>

#include "link_internal.h"

bool link_url_split(const char *url, link_url_parts *out) {
    const char *sep = strstr(url, "://");
    if (!sep || sep == url || (size_t)(sep - url) >= sizeof out->scheme) return false;
    for (const char *c = url; c < sep; ++c)
        if (!((*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') || *c == '+')) return false;
    memcpy(out->scheme, url, (size_t)(sep - url));
    out->scheme[sep - url] = 0;
    const char *rest = sep + 3;
    const char *q = strchr(rest, '?');
    size_t rn = q ? (size_t)(q - rest) : strlen(rest);
    if (rn >= sizeof out->rest) return false;
    memcpy(out->rest, rest, rn);
    out->rest[rn] = 0;
    if ((size_t)snprintf(out->query, sizeof out->query, "%s", q ? q + 1 : "") >= sizeof out->query)
        return false;
    return true;
}

/* Calls back for each "key[=value]" item; stops when f returns true. */
static bool each_item(const char *query, bool (*f)(const char *k, size_t kn, const char *v,
                                                   size_t vn, void *u), void *u) {
    const char *p = query;
    while (*p) {
        const char *end = strchr(p, '&');
        if (!end) end = p + strlen(p);
        const char *eq = memchr(p, '=', (size_t)(end - p));
        const char *v = eq ? eq + 1 : end;
        size_t kn = (size_t)((eq ? eq : end) - p);
        if (kn && f(p, kn, v, (size_t)(end - v), u)) return true;
        p = *end ? end + 1 : end;
    }
    return false;
}

struct get_ctx { const char *key; char *val; size_t cap; };

static bool get_cb(const char *k, size_t kn, const char *v, size_t vn, void *u) {
    struct get_ctx *c = u;
    if (strlen(c->key) != kn || memcmp(k, c->key, kn)) return false;
    if (c->val && c->cap) {
        size_t n = vn < c->cap - 1 ? vn : c->cap - 1;
        memcpy(c->val, v, n);
        c->val[n] = 0;
    }
    return true;
}

bool link_query_get(const char *query, const char *key, char *val, size_t cap) {
    struct get_ctx c = {key, val, cap};
    return each_item(query, get_cb, &c);
}

struct only_ctx { const char *const *keys; char *bad; size_t cap; };

static bool only_cb(const char *k, size_t kn, const char *v, size_t vn, void *u) {
    (void)v; (void)vn;
    struct only_ctx *c = u;
    for (const char *const *key = c->keys; *key; ++key)
        if (strlen(*key) == kn && !memcmp(k, *key, kn)) return false;
    snprintf(c->bad, c->cap, "%.*s", (int)kn, k);
    return true;
}

bool link_query_only(const char *query, const char *const *keys, char *bad, size_t cap) {
    struct only_ctx c = {keys, bad, cap};
    return !each_item(query, only_cb, &c);
}
