/* rheod's log: one timestamped line per event (connections, commands received, programme
 * ends, instabilities, shutdown), to stderr or appended to the --log file.  Callable from
 * either thread; each line is written and flushed whole. */
#ifndef RHD_LOG_H
#define RHD_LOG_H

#include <stddef.h>

/* NULL: stderr.  Returns 0, or -1 with errno set when the file cannot be opened. */
int rhd_log_open(const char *path);
void rhd_log_close(void);
/* Opens the --log file again by its name (after logrotate moved it): 0, or -1 with errno
 * set (the old file is kept then); 1 when logging to stderr (nothing to do). */
int rhd_log_reopen(void);
void rhd_log(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* Copies at most max bytes of text[0..len) into dst[size] with every byte outside
 * 0x20..0x7e shown as '?' and "..." appended when cut: user text is safe to log. */
void rhd_log_clean(char *dst, size_t size, const char *text, size_t len, size_t max);

/* Logs an `err` reply: "client ID < err WORD message (command: LINE)", both cleaned with
 * rhd_log_clean (the line clipped to 200 bytes, the reply to 300; a trailing LF dropped).
 * line may be NULL for a reply to something that was not a command line (what says what
 * it was then).  Does nothing for a reply that is not an `err`. */
void rhd_log_err(unsigned long long client, const char *reply, size_t rlen, const char *line,
                 size_t llen, const char *what);

#endif
