/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Error codes of rheod. Functions return 0 on success or one of these negative codes;
 * the stable word is what the daemon puts on the wire (`err WORD message`). */
#ifndef RH_ERROR_H
#define RH_ERROR_H

/* X(name, value, wire word, default message) */
#define RH_ERRNO_MAP(X)                                                                            \
    X(EINVAL, -1, "bad-argument", "invalid argument")                                              \
    X(ERANGE, -2, "out-of-range", "value out of range")                                            \
    X(ENOMEM, -3, "no-memory", "out of memory")                                                    \
    X(ESTATE, -4, "bad-state", "command makes no sense in the current state")                      \
    X(EUNSTABLE, -5, "unstable", "numerical instability detected")                                 \
    X(EIO, -6, "io", "input/output error")                                                         \
    X(EBUSY, -7, "busy", "busy")                                                                   \
    X(EUNKNOWN, -8, "unknown-command", "unknown command")                                          \
    X(ETOOLONG, -9, "line-too-long", "line too long")                                              \
    X(ENOTASCII, -10, "not-ascii", "line holds bytes that are not printable ASCII")                \
    X(EPERM, -11, "forbidden", "operation not permitted")                                          \
    X(EAUTH, -12, "auth-required", "authenticate first: auth TOKEN")                               \
    X(EQUOTA, -13, "quota", "the data directory's quota would be exceeded")

enum {
#define RH_X(name, value, word, msg) RH_##name = value,
    RH_ERRNO_MAP(RH_X)
#undef RH_X
};

/* Stable wire word for an error code ("internal" for codes not in the table). */
const char *rh_err_word(int code);
/* Default human-readable message for an error code. */
const char *rh_err_msg(int code);

#endif
