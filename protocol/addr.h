/* The address of a network listener: HOST:PORT, loopback only.  No I/O.
 *
 * rheod's --tcp and rheoview's --listen take the same form and refuse the same addresses
 * (one has only a token that would travel in clear, the other no authentication at all),
 * so both parse here and word their refusals themselves. */
#ifndef PROTO_ADDR_H
#define PROTO_ADDR_H

#include <stddef.h>
#include <sys/socket.h>

typedef enum proto_addr_status {
    PROTO_ADDR_OK = 0,
    PROTO_ADDR_SYNTAX,      /* not HOST:PORT with PORT a decimal 0..65535 */
    PROTO_ADDR_NOT_IP,      /* HOST is neither an IPv4 address, "[IPv6]" nor "localhost" */
    PROTO_ADDR_NOT_LOOPBACK /* a valid address outside 127.0.0.0/8 and ::1 */
} proto_addr_status;

/* Parses spec: HOST:PORT with HOST an IPv4 address, an IPv6 one in brackets ("[::1]:7100")
 * or "localhost" (127.0.0.1), PORT 0..65535 (0: any free one; no sign, no blanks).  On
 * PROTO_ADDR_OK *addr holds the address (AF_INET or AF_INET6, port in network order).
 * host (hostlen > 0) gets the HOST part as written, cut to hostlen - 1 bytes, for the
 * caller's message ("" when spec has no HOST:PORT shape). */
proto_addr_status proto_addr_parse(const char *spec, struct sockaddr_storage *addr, char *host,
                                   size_t hostlen);

/* Whether name (a host without brackets or port) is "localhost", an IPv4 address in
 * 127.0.0.0/8 or the IPv6 ::1: 1 or 0.  (rheoview checks a request's Host with it.) */
int proto_addr_is_loopback(const char *name);

/* Whether a peer's or a bound address (len bytes at addr) is AF_INET in 127.0.0.0/8 or
 * AF_INET6 ::1: 1 or 0 (0 also for other families and short lengths). */
int proto_sockaddr_is_loopback(const struct sockaddr *addr, socklen_t len);

#endif
