#include "log.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>
#include <uv.h>

static FILE *log_fp;
static int log_owned;
static char *log_path; /* the --log file, for rhd_log_reopen */
static uv_mutex_t log_mu;
static int log_ready;

int rhd_log_open(const char *path)
{
    if (!log_ready) {
        if (uv_mutex_init(&log_mu) < 0) return -1;
        log_ready = 1;
    }
    if (path) {
        FILE *fp = fopen(path, "a");
        if (!fp) return -1;
        char *copy = strdup(path);
        if (!copy) {
            fclose(fp);
            return -1;
        }
        free(log_path);
        log_path = copy;
        log_fp = fp;
        log_owned = 1;
    } else {
        log_fp = stderr;
        log_owned = 0;
    }
    return 0;
}

int rhd_log_reopen(void)
{
    if (!log_owned || !log_path) return 1; /* stderr stays stderr */
    FILE *fp = fopen(log_path, "a");
    if (!fp) return -1;
    uv_mutex_lock(&log_mu);
    FILE *old = log_fp;
    log_fp = fp;
    uv_mutex_unlock(&log_mu);
    fclose(old);
    return 0;
}

void rhd_log_close(void)
{
    free(log_path);
    log_path = NULL;
    if (log_owned && log_fp) fclose(log_fp);
    log_fp = NULL;
    log_owned = 0;
    if (log_ready) {
        uv_mutex_destroy(&log_mu);
        log_ready = 0;
    }
}

void rhd_log(const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);

    struct timeval tv;
    gettimeofday(&tv, NULL);
    struct tm tm;
    time_t secs = tv.tv_sec;
    gmtime_r(&secs, &tm);
    char stamp[40];
    strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", &tm);

    if (log_ready) uv_mutex_lock(&log_mu);
    FILE *fp = log_fp ? log_fp : stderr; /* under the lock: SIGHUP may swap it */
    fprintf(fp, "%s.%03ldZ rheod[%ld]: %s\n", stamp, (long)(tv.tv_usec / 1000), (long)getpid(),
            msg);
    fflush(fp);
    if (log_ready) uv_mutex_unlock(&log_mu);
}

void rhd_log_clean(char *dst, size_t size, const char *text, size_t len, size_t max)
{
    if (size < 8) {
        if (size) dst[0] = '\0';
        return;
    }
    size_t cut = len > max ? max : len;
    if (cut > size - 4) cut = size - 4;
    size_t i;
    for (i = 0; i < cut; i++) {
        unsigned char c = (unsigned char)text[i];
        dst[i] = (c >= 0x20 && c <= 0x7e) ? (char)c : '?';
    }
    if (cut < len) {
        memcpy(dst + i, "...", 3);
        i += 3;
    }
    dst[i] = '\0';
}

void rhd_log_err(unsigned long long client, const char *reply, size_t rlen, const char *line,
                 size_t llen, const char *what)
{
    if (rlen < 4 || memcmp(reply, "err ", 4) != 0) return;
    while (rlen && (reply[rlen - 1] == '\n' || reply[rlen - 1] == '\r'))
        rlen--;
    char r[320], l[220];
    rhd_log_clean(r, sizeof r, reply, rlen, 300);
    if (line)
        rhd_log_clean(l, sizeof l, line, llen, 200);
    else
        rhd_log_clean(l, sizeof l, what ? what : "", what ? strlen(what) : 0, 200);
    rhd_log("client %llu < %s (%s%s)", client, r, line ? "command: " : "", l);
}
