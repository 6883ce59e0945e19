/* Path policy of the data directory (see datadir.h).
 *
 * The name is checked as text first (length, control bytes, absolute, trailing "/", ".."),
 * then walked component by component below the data directory's real path: every prefix
 * that exists is lstat'ed; a symbolic link in the middle must resolve (realpath) to a
 * directory inside the data directory, a symbolic link as the last component is refused
 * outright (writing through it would replace or fill whatever it points to).  Once a
 * component does not exist, nothing below it can, and the walk stops checking. */
#include "datadir.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "error.h"

/* 1 when `path` is `base` or lies below it. */
static int inside(const char *base, const char *path)
{
    size_t n = strlen(base);
    if (strncmp(base, path, n) != 0) return 0;
    if (n == 1 && base[0] == '/') return 1; /* the data directory is / itself */
    return path[n] == '\0' || path[n] == '/';
}

int rh_datadir_resolve(const char *datadir, const char *name, char *out, size_t outlen, char *why,
                       size_t whylen)
{
    if (!datadir || !*datadir) {
        snprintf(why, whylen, "no data directory is configured: file commands are disabled");
        return RH_ESTATE;
    }
    if (!name || !*name) {
        snprintf(why, whylen, "empty file name");
        return RH_EPERM;
    }
    size_t nlen = strlen(name);
    if (nlen > RH_DATADIR_NAME_MAX) {
        snprintf(why, whylen, "file name longer than %d bytes", RH_DATADIR_NAME_MAX);
        return RH_EPERM;
    }
    for (size_t i = 0; i < nlen; i++) {
        unsigned char c = (unsigned char)name[i];
        if (c < 0x20 || c == 0x7f) {
            snprintf(why, whylen, "file name holds a control character (byte 0x%02x at %zu)", c, i);
            return RH_EPERM;
        }
    }
    if (name[0] == '/') {
        snprintf(why, whylen,
                 "absolute file names are not allowed: names are relative to the data "
                 "directory");
        return RH_EPERM;
    }
    if (name[nlen - 1] == '/') {
        snprintf(why, whylen, "'%.200s' ends in '/': a file name must name a file", name);
        return RH_EPERM;
    }

    char base[PATH_MAX];
    if (!realpath(datadir, base)) {
        snprintf(why, whylen, "data directory '%.200s': %s", datadir, strerror(errno));
        return RH_EIO;
    }
    struct stat st;
    if (stat(base, &st) != 0 || !S_ISDIR(st.st_mode)) {
        snprintf(why, whylen, "data directory '%.200s' is not a directory", datadir);
        return RH_EIO;
    }

    /* first pass: the components as text */
    int ncomp = 0;
    for (const char *p = name; *p;) {
        const char *e = strchr(p, '/');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        if (len == 2 && p[0] == '.' && p[1] == '.') {
            snprintf(why, whylen, "'%.200s': '..' is not allowed in file names", name);
            return RH_EPERM;
        }
        if (len > NAME_MAX) {
            snprintf(why, whylen, "'%.200s': a component is longer than %d bytes", name, NAME_MAX);
            return RH_EPERM;
        }
        if (len > 0 && !(len == 1 && p[0] == '.')) ncomp++;
        p += len;
        if (*p == '/') p++;
    }
    if (ncomp == 0) {
        snprintf(why, whylen, "'%.200s' names no file", name);
        return RH_EPERM;
    }

    /* second pass: build base/comp/comp... and look at what exists */
    char cur[PATH_MAX];
    size_t clen = strlen(base);
    memcpy(cur, base, clen + 1);
    if (clen == 1) clen = 0; /* base "/" : avoid "//x" */
    int seen = 0, exists = 1;
    for (const char *p = name; *p;) {
        const char *e = strchr(p, '/');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        const char *comp = p;
        p += len;
        if (*p == '/') p++;
        if (len == 0 || (len == 1 && comp[0] == '.')) continue;
        seen++;
        int last = seen == ncomp;
        if (clen + 1 + len + 1 > sizeof cur) {
            snprintf(why, whylen, "'%.200s': the path is too long", name);
            return RH_EPERM;
        }
        cur[clen++] = '/';
        memcpy(cur + clen, comp, len);
        clen += len;
        cur[clen] = '\0';
        if (!exists) continue;
        if (lstat(cur, &st) != 0) {
            exists = 0; /* ENOENT, or unreadable: the file operation reports it */
            continue;
        }
        if (S_ISLNK(st.st_mode)) {
            if (last) {
                snprintf(why, whylen, "'%.200s' is a symbolic link: not allowed", name);
                return RH_EPERM;
            }
            char real[PATH_MAX];
            if (!realpath(cur, real)) {
                snprintf(why, whylen, "'%.200s': a symbolic link in it leads nowhere (%s)", name,
                         strerror(errno));
                return RH_EPERM;
            }
            if (!inside(base, real)) {
                snprintf(why, whylen,
                         "'%.200s': a symbolic link in it leads outside the data directory", name);
                return RH_EPERM;
            }
            if (stat(real, &st) != 0 || !S_ISDIR(st.st_mode)) {
                snprintf(why, whylen, "'%.200s': a component is not a directory", name);
                return RH_EPERM;
            }
        } else if (!last && !S_ISDIR(st.st_mode)) {
            snprintf(why, whylen, "'%.200s': a component is not a directory", name);
            return RH_EPERM;
        }
    }
    if (clen + 1 > outlen) {
        snprintf(why, whylen, "resolved path does not fit %zu bytes", outlen);
        return RH_EINVAL;
    }
    memcpy(out, cur, clen + 1);
    return 0;
}
