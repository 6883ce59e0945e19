/* Script mode: commands from a file or stdin, one per line, each sent only after the reply
 * to the one before it has arrived. `#` at the start of a line or after a blank starts a
 * comment; blank lines are skipped. The first err reply stops the script unless
 * --keep-going. While the next line is awaited (stdin from a person or a pipe), the
 * connection is watched too, so async lines show as they come and a daemon that goes
 * away is reported at once. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "line.h"
#include "rheoctl.h"

#define SCRIPT_MAX_LINE 65536

/* Cuts a comment off s and trims blanks at both ends, in place. */
static char *clean_line(char *s)
{
    for (char *p = s; *p; p++)
        if (*p == '#' && (p == s || p[-1] == ' ' || p[-1] == '\t')) {
            *p = '\0';
            break;
        }
    while (*s == ' ' || *s == '\t')
        s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t'))
        s[--n] = '\0';
    return s;
}

static int is_word(const char *cmd, const char *w)
{
    size_t n = strlen(w);
    return strncmp(cmd, w, n) == 0 && (cmd[n] == '\0' || cmd[n] == ' ' || cmd[n] == '\t');
}

/* Waits until the script fd is readable, printing async lines meanwhile. 0, or an exit
 * status when the connection failed. */
static int wait_input(const rc_opts *o, rc_conn *c, int fd)
{
    char why[RC_WHY_LEN] = "";
    for (;;) {
        if (rc_interrupted) return rc_fail(RC_EINTR, NULL);
        struct pollfd p[2] = {{.fd = fd, .events = POLLIN}, {.fd = rc_fd(c), .events = POLLIN}};
        int n = poll(p, 2, -1);
        if (n < 0) {
            if (errno == EINTR) continue;
            snprintf(why, sizeof why, "poll: %s", strerror(errno));
            return rc_fail(RC_EIO, why);
        }
        if (p[1].revents) {
            int rc = rc_poll_async(c, rc_print_async, (void *)o, why, sizeof why);
            if (rc < 0) return rc_fail(rc, why);
        }
        if (p[0].revents) return 0;
    }
}

int rc_script(const rc_opts *o, rc_conn *c)
{
    const char *name = o->file && strcmp(o->file, "-") != 0 ? o->file : "<stdin>";
    int fd = STDIN_FILENO;
    if (o->file && strcmp(o->file, "-") != 0) {
        fd = open(o->file, O_RDONLY | O_CLOEXEC);
        if (fd < 0) {
            fprintf(stderr, "rheoctl: cannot open %s: %s\n", o->file, strerror(errno));
            return RC_EXIT_CONN;
        }
    }
    proto_reader *in = proto_reader_new(SCRIPT_MAX_LINE);
    if (!in) return rc_fail(RC_ENOMEM, NULL);

    int status = RC_EXIT_OK, eof = 0;
    long lineno = 0;
    char ctx[512];
    for (;;) {
        const char *line;
        size_t len;
        int rc = proto_reader_next(in, &line, &len);
        if (rc == 0 && eof) break;
        if (rc == 0) {
            int st = wait_input(o, c, fd);
            if (st) {
                status = st;
                break;
            }
            char buf[65536];
            ssize_t k = read(fd, buf, sizeof buf);
            if (k < 0 && errno == EINTR) continue;
            if (k < 0) {
                fprintf(stderr, "rheoctl: reading %s: %s\n", name, strerror(errno));
                status = RC_EXIT_CONN;
                break;
            }
            if (k == 0) {
                eof = 1;
                /* A last line without its newline is still a line. */
                if (proto_reader_pending(in)) k = 1, buf[0] = '\n';
            }
            if (k > 0 && proto_reader_feed(in, buf, (size_t)k) < 0) {
                status = rc_fail(RC_ENOMEM, NULL);
                break;
            }
            continue;
        }
        lineno++;
        snprintf(ctx, sizeof ctx, "%.480s:%ld", name, lineno);
        if (rc < 0) {
            fprintf(stderr, "rheoctl: %s: line longer than %d bytes\n", ctx, SCRIPT_MAX_LINE);
            status = RC_EXIT_CONN;
            break;
        }
        char *copy = malloc(len + 1);
        if (!copy) {
            status = rc_fail(RC_ENOMEM, NULL);
            break;
        }
        memcpy(copy, line, len);
        copy[len] = '\0';
        char *cmd = clean_line(copy);
        if (*cmd == '\0') {
            free(copy);
            continue;
        }
        if (o->verbose) fprintf(stderr, "> %s\n", cmd);
        int st = rc_do_command(o, c, cmd, ctx);
        int closing = st == RC_EXIT_OK && (is_word(cmd, "quit") || is_word(cmd, "shutdown"));
        free(copy);
        if (st == RC_EXIT_ERR) {
            status = RC_EXIT_ERR;
            if (!o->keep_going) {
                fprintf(stderr, "rheoctl: stopped at %s (-k to go on after errors)\n", ctx);
                break;
            }
        } else if (st != RC_EXIT_OK) {
            status = st;
            break;
        }
        if (closing) break; /* the daemon hangs up after these: nothing more can be sent */
    }
    proto_reader_free(in);
    if (fd != STDIN_FILENO) close(fd);
    return status;
}
