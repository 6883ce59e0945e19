#include "error.h"

const char *rh_err_word(int code)
{
    switch (code) {
#define RH_X(name, value, word, msg)                                                               \
    case value:                                                                                    \
        return word;
        RH_ERRNO_MAP(RH_X)
#undef RH_X
    }
    return "internal";
}

const char *rh_err_msg(int code)
{
    switch (code) {
#define RH_X(name, value, word, msg)                                                               \
    case value:                                                                                    \
        return msg;
        RH_ERRNO_MAP(RH_X)
#undef RH_X
    }
    return "internal error";
}
