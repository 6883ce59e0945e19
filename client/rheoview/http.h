/* rheoview's web server: libmicrohttpd, one thread per HTTP connection, on a loopback
 * address only.
 *
 *   GET  /                 the page (index.html) and its static files, read at start from
 *                          the www directory (a fixed list: nothing else on disk is served)
 *   GET  /events           Server-Sent Events: `event: update` with a JSON update (state.h)
 *                          at most every RV_SSE_PERIOD seconds, a comment as keep-alive
 *   GET  /api/state        one full update as JSON
 *   POST /api/CMD          CMD = pause|resume|stop|set-rate|set-stress (body: the number for
 *                          the last two): sends the protocol command, answers
 *                          {"command","ok","reply"}; 403 unless --control
 *
 * Every request must name this server in Host (a loopback address or localhost, with its
 * port: a DNS-rebinding page is refused); a POST must also carry `X-Rheoview: 1` (a header
 * a cross-site page cannot send without a CORS preflight, which is never granted) and, when
 * it has an Origin, the Origin of this server. Refusals are 403 with a line saying why. */
#ifndef RV_HTTP_H
#define RV_HTTP_H

#include <stddef.h>
#include <sys/socket.h>

#include "state.h"

#define RV_SSE_PERIOD    0.25 /* seconds between two updates to one browser, at most 4/s */
#define RV_SSE_KEEPALIVE 5.0  /* a comment after this long without an update */
#define RV_CTL_TIMEOUT   30.0 /* seconds a control request waits for rheod's reply */
#define RV_MAX_BODY      64   /* bytes of a POST body */

typedef struct rv_http rv_http;

/* HOST:PORT (IPv4, [IPv6] or localhost; PORT 0..65535, 0: any free one) that must be a
 * loopback address. 0, or -1 with why set. */
int rv_listen_parse(const char *spec, struct sockaddr_storage *ss, char *why, size_t wl);

/* Loads the static files from www and starts serving. 0, or -1 with why set. */
int rv_http_start(rv_http **out, rv_state *s, const struct sockaddr_storage *ss, const char *www,
                  char *why, size_t wl);
int rv_http_port(const rv_http *h);
/* Sets s->quit, wakes every stream and stops the server (joins its threads). */
void rv_http_stop(rv_http *h);

#endif
