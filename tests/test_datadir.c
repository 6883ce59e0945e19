/* Path policy of the data directory: what rh_datadir_resolve lets through and what it
 * refuses, against a scratch directory with files, subdirectories and symbolic links. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "datadir.h"
#include "error.h"
#include "testutil.h"

static char base[1024], real_base[PATH_MAX];

static void touch(const char *rel)
{
    char p[PATH_MAX];
    snprintf(p, sizeof p, "%s/%s", base, rel);
    FILE *f = fopen(p, "w");
    if (f) fclose(f);
}

static void mkd(const char *rel)
{
    char p[PATH_MAX];
    snprintf(p, sizeof p, "%s/%s", base, rel);
    mkdir(p, 0700);
}

static void lnk(const char *target, const char *rel)
{
    char p[PATH_MAX];
    snprintf(p, sizeof p, "%s/%s", base, rel);
    if (symlink(target, p) != 0) perror("symlink");
}

/* The name resolves, to real_base + "/" + expect. */
static void ok(const char *name, const char *expect)
{
    char out[PATH_MAX], why[256] = "", want[PATH_MAX + 256];
    int rc = rh_datadir_resolve(base, name, out, sizeof out, why, sizeof why);
    snprintf(want, sizeof want, "%s/%.200s", real_base, expect);
    CHECK(rc == 0 && strcmp(out, want) == 0, "accepted '%s' -> %s", name, rc == 0 ? out : why);
}

static void refused(const char *label, const char *name, int code)
{
    char out[PATH_MAX] = "untouched", why[256] = "";
    int rc = rh_datadir_resolve(base, name, out, sizeof out, why, sizeof why);
    CHECK(rc == code && why[0] && strcmp(out, "untouched") == 0, "refused %s (%s): %s", label,
          rh_err_word(rc), why);
}

static void accepted(void)
{
    ok("a.h5", "a.h5");
    ok("new.h5", "new.h5");
    ok("sub/b.h5", "sub/b.h5");
    ok("sub/deep/new.h5", "sub/deep/new.h5");
    ok("./a.h5", "a.h5");
    ok("sub//b.h5", "sub/b.h5");
    ok("sub/./b.h5", "sub/b.h5");
    ok("in/b.h5", "in/b.h5");
    ok("sub/back/b.h5", "sub/back/b.h5");
    ok("nodir/x.h5", "nodir/x.h5"); /* missing directories are the file operation's business */
    ok(".hidden", ".hidden");
    ok("...", "...");
    ok("a..b", "a..b");
    ok("with space.h5", "with space.h5");
}

static void refused_names(void)
{
    refused("empty name", "", RH_EPERM);
    refused("absolute", "/etc/passwd", RH_EPERM);
    refused("absolute root", "/", RH_EPERM);
    refused("dot-dot", "..", RH_EPERM);
    refused("leading dot-dot", "../x.h5", RH_EPERM);
    refused("inner dot-dot", "sub/../a.h5", RH_EPERM);
    refused("trailing dot-dot", "sub/..", RH_EPERM);
    refused("escaping dot-dot", "sub/../../x", RH_EPERM);
    refused("dot alone", ".", RH_EPERM);
    refused("trailing slash", "sub/", RH_EPERM);
    refused("newline", "a\nb.h5", RH_EPERM);
    refused("tab", "a\tb.h5", RH_EPERM);
    refused("escape", "a\033[2Jb", RH_EPERM);
    refused("DEL", "a\177b", RH_EPERM);
    refused("link out (directory)", "out/x.h5", RH_EPERM);
    refused("link to parent", "up/x.h5", RH_EPERM);
    refused("final link inside", "alias.h5", RH_EPERM);
    refused("final link outside", "passwd", RH_EPERM);
    refused("dangling link", "dangling", RH_EPERM);
    refused("dangling link as directory", "dangling/x.h5", RH_EPERM);
    refused("file as directory", "a.h5/x.h5", RH_EPERM);
    char longname[RH_DATADIR_NAME_MAX + 2];
    memset(longname, 'a', sizeof longname - 1);
    longname[sizeof longname - 1] = '\0';
    refused("over-long name", longname, RH_EPERM);
    char longcomp[NAME_MAX + 2];
    memset(longcomp, 'b', sizeof longcomp - 1);
    longcomp[sizeof longcomp - 1] = '\0';
    refused("over-long component", longcomp, RH_EPERM);
}

/* the data directory itself */
static void the_directory(void)
{
    char out[PATH_MAX], why[256];
    CHECK(rh_datadir_resolve(NULL, "a.h5", out, sizeof out, why, sizeof why) == RH_ESTATE,
          "no data directory: %s", why);
    CHECK(rh_datadir_resolve("", "a.h5", out, sizeof out, why, sizeof why) == RH_ESTATE,
          "empty data directory: %s", why);
    char missing[PATH_MAX + 16];
    snprintf(missing, sizeof missing, "%s/none", base);
    CHECK(rh_datadir_resolve(missing, "a.h5", out, sizeof out, why, sizeof why) == RH_EIO,
          "missing data directory: %s", why);
    snprintf(missing, sizeof missing, "%s/a.h5", base);
    CHECK(rh_datadir_resolve(missing, "x.h5", out, sizeof out, why, sizeof why) == RH_EIO,
          "data directory that is a file: %s", why);
    char via[PATH_MAX + 16], want[PATH_MAX + 16];
    snprintf(via, sizeof via, "%s/in", base); /* the data directory reached through a link */
    snprintf(want, sizeof want, "%s/sub/b.h5", real_base);
    int rc = rh_datadir_resolve(via, "b.h5", out, sizeof out, why, sizeof why);
    CHECK(rc == 0 && strcmp(out, want) == 0, "data directory through a link resolves to %s",
          rc == 0 ? out : why);
    rc = rh_datadir_resolve(via, "back/b.h5", out, sizeof out, why, sizeof why);
    CHECK(rc == 0, "link inside a linked data directory still inside (%s)", rc ? why : out);
    rc = rh_datadir_resolve(via, "../a.h5", out, sizeof out, why, sizeof why);
    CHECK(rc == RH_EPERM, "dot-dot from a linked data directory refused: %s", why);
    char small[8];
    CHECK(rh_datadir_resolve(base, "a.h5", small, sizeof small, why, sizeof why) == RH_EINVAL,
          "too small output buffer: %s", why);
}

static const tu_case cases[] = {
    TU_CASE(accepted), TU_CASE(refused_names), TU_CASE(the_directory), {0}};

int main(int argc, char **argv)
{
    const char *tmp = getenv("TMPDIR");
    snprintf(base, sizeof base, "%s/rheod-datadir-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(base)) {
        perror("mkdtemp");
        return 1;
    }
    if (!realpath(base, real_base)) return 1;
    char outside[1100];
    snprintf(outside, sizeof outside, "%s-outside", base);
    mkdir(outside, 0700);

    touch("a.h5");
    mkd("sub");
    touch("sub/b.h5");
    mkd("sub/deep");
    lnk("sub", "in");             /* relative link to a directory inside */
    lnk(outside, "out");          /* absolute link to a directory outside */
    lnk("..", "up");              /* relative link to the parent */
    lnk("a.h5", "alias.h5");      /* a file that is a link, even one pointing inside */
    lnk("/etc/passwd", "passwd"); /* a file that is a link pointing outside */
    lnk("nowhere", "dangling");   /* a dangling link */
    lnk("../sub", "sub/back");    /* inside, through a relative ".." in the target */

    int rc = tu_main(argc, argv, cases);
    char cmd[2400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' '%s'", base, outside);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", base);
    return rc;
}
