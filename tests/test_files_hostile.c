/* Files a hostile local user or an unlucky operator hands the core (issue 15):
 *   - a FIFO (or any non-regular file) where a LAMMPS data file or a checkpoint is read, or
 *     where save puts its temporary file: refused at once, never a blocked open() or read();
 *   - a save that fails in the middle (the file size limit, RLIMIT_FSIZE with SIGXFSZ
 *     ignored, so every write past it fails with EFBIG): the message says what the system
 *     said, no temporary file is left, no HDF5 object stays open (H5Fget_obj_count), and a
 *     save after it works;
 *   - damaged checkpoints (truncated, bytes flipped in object headers): every refused load
 *     leaves no HDF5 object open;
 *   - configurations no other command would make (a 1e300 box, a coordinate at 1e308, a
 *     box that makes phi leave its range): refused by import, by load, by set-phi alike.
 * Every step runs under alarm(): a blocked open() fails the test instead of hanging it.
 * The process exits through exit() like the daemon does, so an HDF5 object left open
 * shows as a crash or a LeakSanitizer report at exit under the sanitizer build. */
#include <hdf5.h>

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "checkpoint.h"
#include "error.h"
#include "isolate.h"
#include "lammps_data.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

static char dir[512];

static void pathof(char *out, size_t len, const char *name)
{
    snprintf(out, len, "%s/%s", dir, name);
}

static ssize_t open_objects(void)
{
    return H5Fget_obj_count((hid_t)H5F_OBJ_ALL, H5F_OBJ_ALL);
}

static void on_alarm(int sig)
{
    (void)sig;
    static const char msg[] = "FAIL blocked for 20 s (a FIFO opened or read?)\n";
    ssize_t w = write(1, msg, sizeof msg - 1);
    (void)w;
    _exit(1);
}

static unsigned char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    unsigned char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    *len = (size_t)n;
    return b;
}

static void spit(const char *path, const unsigned char *b, size_t len)
{
    FILE *f = fopen(path, "wb");
    if (!f) return;
    if (fwrite(b, 1, len, f) != len) perror("spit");
    fclose(f);
}

static int count_tmp(const char *stem)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "ls -a '%s' | grep -c '^%s\\.tmp\\.' > /dev/null", dir, stem);
    return system(cmd) == 0;
}

/* ---- non-regular files ---- */

static void fifos(rh_sim *s)
{
    char fifo[600], why[512];
    pathof(fifo, sizeof fifo, "pipe.data");
    CHECK(mkfifo(fifo, 0600) == 0, "mkfifo %s", fifo);
    alarm(20);
    int rc = rh_lammps_read(s, fifo, why, sizeof why);
    CHECK(rc == RH_EIO && strstr(why, "not a regular file"),
          "import of a FIFO: refused at once (rc %d): %s", rc, why);
    rh_sim *t = NULL;
    rc = rh_checkpoint_load(&t, NULL, fifo, NULL, why, sizeof why);
    CHECK(rc == RH_EIO && !t && strstr(why, "not a regular file"),
          "load of a FIFO: refused at once (rc %d): %s", rc, why);
    rc = rh_lammps_read(s, dir, why, sizeof why);
    CHECK(rc == RH_EIO && strstr(why, "directory"), "import of a directory: refused: %s", why);

    /* a FIFO where save puts its file: replaced (save replaces what is there), not opened */
    char ck[600];
    pathof(ck, sizeof ck, "f.h5");
    CHECK(mkfifo(ck, 0600) == 0, "mkfifo %s", ck);
    rc = rh_checkpoint_save(s, NULL, ck, NULL, why, sizeof why);
    struct stat st;
    CHECK(rc == 0 && stat(ck, &st) == 0 && S_ISREG(st.st_mode),
          "save onto a FIFO: saved, a regular file in its place (rc %d): %s", rc, rc ? why : "ok");
    alarm(0);
    CHECK(open_objects() == 0, "no HDF5 object open after the FIFOs (%zd)", open_objects());
    unlink(fifo);
}

/* ---- a save that fails in the middle ---- */

static void failed_save(rh_sim *big)
{
    char ck[600], ok[600], why[512] = "";
    pathof(ck, sizeof ck, "full.h5");
    pathof(ok, sizeof ok, "afterwards.h5");
    struct rlimit old, lim;
    getrlimit(RLIMIT_FSIZE, &old);
    void (*prev)(int) = signal(SIGXFSZ, SIG_IGN);
    /* a few limits, so that the failure comes at different points of the layout */
    const rlim_t limits[] = {4096, 30000, 120000, 200000};
    int all_failed = 1, all_closed = 1, all_said = 1, no_tmp = 1;
    char first[512] = "";
    for (size_t k = 0; k < sizeof limits / sizeof *limits; k++) {
        lim = old;
        lim.rlim_cur = limits[k];
        setrlimit(RLIMIT_FSIZE, &lim);
        int rc = rh_checkpoint_save(big, NULL, ck, NULL, why, sizeof why);
        setrlimit(RLIMIT_FSIZE, &old);
        if (rc != RH_EIO) all_failed = 0;
        if (open_objects() != 0) {
            all_closed = 0;
            printf("     limit %lu: %zd HDF5 objects still open\n", (unsigned long)limits[k],
                   open_objects());
        }
        if (!strstr(why, strerror(EFBIG))) {
            all_said = 0;
            printf("     limit %lu: %s\n", (unsigned long)limits[k], why);
        }
        if (count_tmp("full.h5")) no_tmp = 0;
        if (k == 1) snprintf(first, sizeof first, "%s", why);
    }
    signal(SIGXFSZ, prev);
    struct stat st;
    CHECK(all_failed && stat(ck, &st) != 0, "save past the file size limit fails, no file left");
    CHECK(no_tmp, "no temporary file left behind");
    CHECK(all_closed, "no HDF5 object open after the failed saves");
    CHECK(all_said, "the message says what the system said ('%s'), e.g.: %s", strerror(EFBIG),
          first);
    int rc = rh_checkpoint_save(big, NULL, ok, NULL, why, sizeof why);
    rh_sim *t = NULL;
    int rc2 = rc ? rc : rh_checkpoint_load(&t, NULL, ok, NULL, why, sizeof why);
    CHECK(rc == 0 && rc2 == 0, "a save and a load after them work: %s", rc || rc2 ? why : "ok");
    rh_sim_free(t);
    CHECK(open_objects() == 0, "no HDF5 object open after that");
}

/* ---- damaged checkpoints ---- */

static void damaged_loads(rh_sim *s)
{
    char good[600], bad[600], why[512];
    pathof(good, sizeof good, "good.h5");
    pathof(bad, sizeof bad, "bad.h5");
    int rc = rh_checkpoint_save(s, NULL, good, NULL, why, sizeof why);
    CHECK(rc == 0, "reference checkpoint saved: %s", rc ? why : "ok");
    size_t len = 0;
    unsigned char *img = slurp(good, &len);
    if (!img) return;
    /* the object headers of the state's datasets */
    const char *objs[] = {"state/x", "state/fx", "nlist/nbr", "parameters/phi", "meta"};
    haddr_t addr[5];
    hid_t f = H5Fopen(good, H5F_ACC_RDONLY, H5P_DEFAULT);
    for (int i = 0; i < 5; i++) {
        H5O_info_t oi;
        addr[i] = f >= 0 && H5Oget_info_by_name(f, objs[i], &oi, H5P_DEFAULT) >= 0 ? oi.addr
                                                                                   : HADDR_UNDEF;
    }
    if (f >= 0) H5Fclose(f);
    int refused = 0, open_after = 0, total = 0;
    char example[512] = "";
    for (int i = 0; i < 5; i++) {
        if (addr[i] == HADDR_UNDEF || addr[i] + 64 > len) continue;
        for (int k = 0; k < 48; k++) {
            img[addr[i] + (size_t)k] ^= 0x10;
            spit(bad, img, len);
            img[addr[i] + (size_t)k] ^= 0x10;
            rh_sim *t = NULL;
            rc = rh_checkpoint_load(&t, NULL, bad, NULL, why, sizeof why);
            total++;
            if (rc < 0) {
                refused++;
                if (!example[0]) snprintf(example, sizeof example, "%s", why);
            }
            rh_sim_free(t);
            if (open_objects() != 0) open_after++;
        }
    }
    const size_t cuts[] = {8, 100, 2000, len / 3, len / 2, len - 1};
    for (size_t k = 0; k < sizeof cuts / sizeof *cuts; k++) {
        spit(bad, img, cuts[k]);
        rh_sim *t = NULL;
        rc = rh_checkpoint_load(&t, NULL, bad, NULL, why, sizeof why);
        total++;
        refused += rc < 0;
        rh_sim_free(t);
        if (open_objects() != 0) open_after++;
    }
    free(img);
    CHECK(total == 246 && refused > 200,
          "%d damaged checkpoints (one bit in 5 object headers, 6 truncations): %d refused, "
          "e.g.: %s",
          total, refused, example);
    CHECK(open_after == 0, "no HDF5 object open after any refused load (%d left some)", open_after);
}

/* ---- configurations no command may make ---- */

static int write_lammps(const char *path, double L, double x0, const char *extra)
{
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fprintf(f,
            "test\n\n2 atoms\n2 atom types\n\n0 %.17g xlo xhi\n0 %.17g ylo yhi\n"
            "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n",
            L, L);
    fprintf(f, "1 1 1 1.5 %.17g 1 0\n2 1 1 1.5 3 3 0\n%s", x0, extra ? extra : "");
    return fclose(f);
}

static void impossible(void)
{
    char why[512], path[600];
    pathof(path, sizeof path, "bad.data");
    rh_params p;
    rh_params_default(&p);
    p.n = 2;
    rh_sim *s = NULL;
    if (rh_sim_new(&s, &p, why, sizeof why) < 0) {
        CHECK(0, "a sample of 2: %s", why);
        return;
    }
    int rc;
    /* a box of 1e300: phi = 0, outside its range */
    write_lammps(path, 1e300, 1, NULL);
    rc = rh_lammps_read(s, path, why, sizeof why);
    CHECK(rc == RH_ERANGE && strstr(why, "phi"), "a 1e300 box: refused (rc %d): %s", rc, why);
    /* a box that makes phi too small (1e-5 < 1e-4) */
    write_lammps(path, 300, 1, NULL);
    rc = rh_lammps_read(s, path, why, sizeof why);
    CHECK(rc == RH_ERANGE && strstr(why, "phi"), "a box of phi 1.7e-5: refused: %s", why);
    /* a coordinate at 1e308, and one far outside the box */
    write_lammps(path, 4, 1e308, NULL);
    rc = rh_lammps_read(s, path, why, sizeof why);
    CHECK(rc == RH_ERANGE && strstr(why, "outside"), "x = 1e308: refused (rc %d): %s", rc, why);
    write_lammps(path, 4, -9, NULL);
    rc = rh_lammps_read(s, path, why, sizeof why);
    CHECK(rc == RH_ERANGE, "x = -9 in a box of 4: refused: %s", why);
    CHECK(!rh_sim_prepared(s), "the sample was left alone by the refused imports");
    rh_sim_free(s);

    /* set-phi cannot leave the range either, and keeps L finite */
    s = ts_make(50, 0.5, 0.1, 1);
    if (!s) return;
    double L0 = s->L;
    rc = rh_sim_set_phi(s, 1e-5, why, sizeof why);
    CHECK(rc == RH_ERANGE && s->L == L0, "set-phi 1e-5: refused, L unchanged: %s", why);
    rc = rh_sim_set_phi(s, NAN, why, sizeof why);
    CHECK(rc == RH_ERANGE && s->L == L0, "set-phi nan: refused: %s", why);

    /* a checkpoint whose state another command would refuse: a position at 1e308, or an L
     * that does not match phi, is refused on load (the checksum forged to match) */
    char ck[600];
    pathof(ck, sizeof ck, "forged.h5");
    double x0 = s->x[3];
    s->x[3] = 1e308;
    rc = rh_checkpoint_save(s, NULL, ck, NULL, why, sizeof why);
    s->x[3] = x0;
    rh_sim *t = NULL;
    rc = rc ? rc : rh_checkpoint_load(&t, NULL, ck, NULL, why, sizeof why);
    CHECK(rc == RH_EIO && !t && strstr(why, "outside"),
          "a checkpoint with x = 1e308 (checksum valid): refused: %s", why);
    rh_sim_free(t);
    t = NULL;
    double L = s->L;
    s->L = 1e300;
    rc = rh_checkpoint_save(s, NULL, ck, NULL, why, sizeof why);
    s->L = L;
    rc = rc ? rc : rh_checkpoint_load(&t, NULL, ck, NULL, why, sizeof why);
    CHECK(rc == RH_EIO && !t, "a checkpoint with L = 1e300: refused: %s", why);
    rh_sim_free(t);
    rh_sim_free(s);
    CHECK(open_objects() == 0, "no HDF5 object open");
}

/* ---- the child process itself ---- */

static int child_crashes(void *arg, char *why, size_t whylen)
{
    (void)arg, (void)why, (void)whylen;
    raise(SIGILL); /* as a library crashing on a hostile file */
    return 0;
}

static int child_loops(void *arg, char *why, size_t whylen)
{
    (void)arg, (void)why, (void)whylen;
    while (pause() != 42) {
    }
    return 0;
}

static int child_answers(void *arg, char *why, size_t whylen)
{
    *(int *)arg = 42; /* the child's copy: the caller's stays */
    snprintf(why, whylen, "from the child");
    return RH_ERANGE;
}

static void isolation(void)
{
    char why[512];
    int v = 7;
    int rc = rh_isolated(child_answers, &v, 0, "x", why, sizeof why);
    CHECK(rc == RH_ERANGE && strcmp(why, "from the child") == 0 && v == 7,
          "a child's result and message come back, its memory stays its own (rc %d: %s)", rc, why);
    rc = rh_isolated(child_crashes, NULL, 0, "'c.h5' is not a usable checkpoint", why, sizeof why);
    CHECK(rc == RH_EIO && strstr(why, "'c.h5' is not a usable checkpoint: "),
          "a child that crashes: RH_EIO, said so: %s", why);
    rc = rh_isolated(child_loops, NULL, 1.0, "'l.h5' is not a usable checkpoint", why, sizeof why);
    CHECK(rc == RH_EIO && strstr(why, "no result after 1 s"),
          "a child that never finishes: killed after its time: %s", why);
}

/* Two prepared samples shared by the cases (made in main) */
static rh_sim *small_s, *big_s;

static void fifos_case(void)
{
    fifos(small_s);
}

static void failed_save_case(void)
{
    failed_save(big_s);
}

static void damaged_loads_case(void)
{
    damaged_loads(small_s);
}

static const tu_case cases[] = {TU_CASE(isolation),        TU_CASE(fifos_case),
                                TU_CASE(failed_save_case), TU_CASE(damaged_loads_case),
                                TU_CASE(impossible),       {0}};

int main(int argc, char **argv)
{
    signal(SIGALRM, on_alarm);
    const char *base = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/rheod-hostile.XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    small_s = ts_make(300, 0.8, 0.1, 3);
    big_s = ts_make(2000, 0.8, 0.1, 4);
    if (!small_s || !big_s) return 1;
    int rc = tu_main(argc, argv, cases);
    rh_sim_free(small_s);
    rh_sim_free(big_s);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) printf("     could not remove %s\n", dir);
    return rc;
}
