#include "listen.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/un.h>
#include <unistd.h>

#include "addr.h"
#include "log.h"

int rhd_tcp_parse(const char *spec, struct sockaddr_storage *addr, char *why, size_t whylen)
{
    char host[64];
    switch (proto_addr_parse(spec, addr, host, sizeof host)) {
    case PROTO_ADDR_OK:
        return 0;
    case PROTO_ADDR_NOT_IP:
        snprintf(why, whylen, "--tcp %.80s: '%.63s' is not an IP address", spec, host);
        break;
    case PROTO_ADDR_NOT_LOOPBACK:
        snprintf(why, whylen,
                 "--tcp %.80s: refusing a non-loopback address (a token over plain TCP is no "
                 "protection on a network; use 127.0.0.1 or [::1])",
                 spec);
        break;
    case PROTO_ADDR_SYNTAX:
    default:
        snprintf(why, whylen, "--tcp %.80s: expected HOST:PORT, e.g. 127.0.0.1:7100", spec);
    }
    return RHD_EXIT_USAGE;
}

/* Whether a daemon is listening at path: 1 yes, 0 no (stale file removed), or an exit
 * status with why set. */
static int probe(const char *path, char *why, size_t whylen)
{
    struct stat st;
    if (lstat(path, &st) < 0) {
        if (errno == ENOENT) return 0;
        snprintf(why, whylen, "cannot stat %s: %s", path, strerror(errno));
        return RHD_EXIT_FAIL;
    }
    if (!S_ISSOCK(st.st_mode)) {
        snprintf(why, whylen, "%s exists and is not a socket: not touching it", path);
        return RHD_EXIT_FAIL;
    }
    int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        snprintf(why, whylen, "socket: %s", strerror(errno));
        return RHD_EXIT_FAIL;
    }
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    memcpy(sa.sun_path, path, strlen(path) + 1);
    int rc = connect(fd, (struct sockaddr *)&sa, sizeof sa);
    int err = errno;
    close(fd);
    if (rc == 0) {
        snprintf(why, whylen, "another daemon is listening on %s: not taking it over", path);
        return RHD_EXIT_FAIL;
    }
    if (err == ENOENT) return 0;
    if (err != ECONNREFUSED) {
        snprintf(why, whylen, "cannot probe %s: %s", path, strerror(err));
        return RHD_EXIT_FAIL;
    }
    if (unlink(path) < 0 && errno != ENOENT) {
        snprintf(why, whylen, "cannot remove the stale socket %s: %s", path, strerror(errno));
        return RHD_EXIT_FAIL;
    }
    rhd_log("removed the stale socket %s (nobody was listening)", path);
    return 0;
}

/* Whether the directory that would hold path exists (a socket "name" alone: the current
 * directory). */
static int dir_exists(const char *path)
{
    const char *slash = strrchr(path, '/');
    if (!slash) return 1;
    char dir[sizeof((struct sockaddr_un *)0)->sun_path];
    size_t n = slash == path ? 1 : (size_t)(slash - path);
    if (n >= sizeof dir) return 1;
    memcpy(dir, path, n);
    dir[n] = '\0';
    struct stat st;
    return stat(dir, &st) == 0 && S_ISDIR(st.st_mode);
}

int rhd_unix_bind(uv_pipe_t *h, const char *path, struct stat *st, char *why, size_t whylen)
{
    struct sockaddr_un sa;
    if (!*path || strlen(path) >= sizeof sa.sun_path) {
        snprintf(why, whylen, "socket path must be 1 to %zu bytes long", sizeof sa.sun_path - 1);
        return RHD_EXIT_USAGE;
    }
    int rc = probe(path, why, whylen);
    if (rc) return rc;
    /* owner-only from the start: no window in which the file is open to others */
    mode_t old = umask(0077);
    rc = uv_pipe_bind(h, path);
    umask(old);
    if (rc < 0) {
        /* libuv reports a missing directory as EACCES (Windows' word for it): say what it
         * is, since "permission denied" sends a user (even root) after the wrong cause */
        if (rc == UV_EACCES && !dir_exists(path)) {
            snprintf(why, whylen, "cannot bind %s: no such directory (create it first)", path);
            return RHD_EXIT_FAIL;
        }
        snprintf(why, whylen, "cannot bind %s: %s", path, uv_strerror(rc));
        return RHD_EXIT_FAIL;
    }
    if (chmod(path, 0600) < 0 || stat(path, st) < 0) {
        snprintf(why, whylen, "cannot set the mode of %s: %s", path, strerror(errno));
        unlink(path);
        return RHD_EXIT_FAIL;
    }
    return 0;
}

void rhd_unix_remove(const char *path, const struct stat *st)
{
    struct stat now;
    if (lstat(path, &now) == 0 && now.st_dev == st->st_dev && now.st_ino == st->st_ino)
        unlink(path);
}
