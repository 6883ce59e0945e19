/* The listening sockets: a Unix socket only its owner can use, and optionally TCP on a
 * loopback address (its clients authenticate with a token, which over a network would
 * travel in clear: nothing but loopback is accepted). */
#ifndef RHD_LISTEN_H
#define RHD_LISTEN_H

#include <stddef.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <uv.h>

/* Exit statuses of the daemon for a failed start. */
#define RHD_EXIT_FAIL  1 /* the environment: socket in use, cannot bind, ... */
#define RHD_EXIT_USAGE 2 /* the command line: a bad option or a refused address */

/* HOST:PORT with HOST an IPv4 address, "[IPv6]" or "localhost"; PORT 0..65535 (0: any).
 * Returns 0, or RHD_EXIT_USAGE with why set (also for a non-loopback address). */
int rhd_tcp_parse(const char *spec, struct sockaddr_storage *addr, char *why, size_t whylen);

/* Binds h (uv_pipe_init'ed) to path with mode 0600.  A socket file left by a dead daemon
 * (connect() refused) is replaced; one a live daemon listens on is not.  *st gets the
 * bound file's identity for rhd_unix_remove.  Returns 0, RHD_EXIT_FAIL or RHD_EXIT_USAGE
 * with why set. */
int rhd_unix_bind(uv_pipe_t *h, const char *path, struct stat *st, char *why, size_t whylen);

/* Removes path if it is still the socket we bound (st from rhd_unix_bind). */
void rhd_unix_remove(const char *path, const struct stat *st);

#endif
