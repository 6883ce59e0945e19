#include "addr.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int proto_sockaddr_is_loopback(const struct sockaddr *addr, socklen_t len)
{
    if (addr->sa_family == AF_INET && len >= (socklen_t)sizeof(struct sockaddr_in))
        return (ntohl(((const struct sockaddr_in *)addr)->sin_addr.s_addr) >> 24) == 127;
    if (addr->sa_family == AF_INET6 && len >= (socklen_t)sizeof(struct sockaddr_in6))
        return IN6_IS_ADDR_LOOPBACK(&((const struct sockaddr_in6 *)addr)->sin6_addr);
    return 0;
}

int proto_addr_is_loopback(const char *name)
{
    struct sockaddr_in a4 = {.sin_family = AF_INET};
    struct sockaddr_in6 a6 = {.sin6_family = AF_INET6};
    if (strcmp(name, "localhost") == 0) return 1;
    if (inet_pton(AF_INET, name, &a4.sin_addr) == 1)
        return proto_sockaddr_is_loopback((const struct sockaddr *)&a4, sizeof a4);
    if (inet_pton(AF_INET6, name, &a6.sin6_addr) == 1)
        return proto_sockaddr_is_loopback((const struct sockaddr *)&a6, sizeof a6);
    return 0;
}

proto_addr_status proto_addr_parse(const char *spec, struct sockaddr_storage *addr, char *host,
                                   size_t hostlen)
{
    char h[64]; /* longer than any IPv6 text form (45 bytes) */
    const char *colon;
    if (host && hostlen) host[0] = '\0';
    if (spec[0] == '[') {
        const char *close = strchr(spec, ']');
        if (!close || close[1] != ':' || (size_t)(close - spec - 1) >= sizeof h)
            return PROTO_ADDR_SYNTAX;
        memcpy(h, spec + 1, (size_t)(close - spec - 1));
        h[close - spec - 1] = '\0';
        colon = close + 1;
    } else {
        colon = strrchr(spec, ':');
        if (!colon || (size_t)(colon - spec) >= sizeof h) return PROTO_ADDR_SYNTAX;
        memcpy(h, spec, (size_t)(colon - spec));
        h[colon - spec] = '\0';
    }
    if (host && hostlen) snprintf(host, hostlen, "%s", h);
    const char *port_s = colon + 1;
    if (port_s[0] < '0' || port_s[0] > '9') return PROTO_ADDR_SYNTAX; /* no sign, no blank */
    char *end;
    errno = 0;
    long port = strtol(port_s, &end, 10);
    if (*end || errno || port > 65535) return PROTO_ADDR_SYNTAX;

    const char *ip = strcmp(h, "localhost") == 0 ? "127.0.0.1" : h;
    memset(addr, 0, sizeof *addr);
    struct sockaddr_in *a4 = (struct sockaddr_in *)addr;
    struct sockaddr_in6 *a6 = (struct sockaddr_in6 *)addr;
    if (spec[0] != '[' && inet_pton(AF_INET, ip, &a4->sin_addr) == 1) {
        a4->sin_family = AF_INET;
        a4->sin_port = htons((uint16_t)port);
        return proto_sockaddr_is_loopback((const struct sockaddr *)a4, sizeof *a4)
                   ? PROTO_ADDR_OK
                   : PROTO_ADDR_NOT_LOOPBACK;
    }
    if (spec[0] == '[' && inet_pton(AF_INET6, ip, &a6->sin6_addr) == 1) {
        a6->sin6_family = AF_INET6;
        a6->sin6_port = htons((uint16_t)port);
        return proto_sockaddr_is_loopback((const struct sockaddr *)a6, sizeof *a6)
                   ? PROTO_ADDR_OK
                   : PROTO_ADDR_NOT_LOOPBACK;
    }
    return PROTO_ADDR_NOT_IP;
}
