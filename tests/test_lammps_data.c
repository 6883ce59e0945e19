/* Tests of core/io/lammps_data.c: the write/read round trip is bit for bit, a file written by
 * LAMMPS itself parses (when lmp is installed; skipped with a message otherwise), and
 * truncated, corrupt and foreign files are refused cleanly, leaving the sample unchanged.
 * Cases and checks as tests/testutil.h runs them. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "error.h"
#include "lammps_data.h"
#include "sim.h"
#include "testutil.h"

static char dir[256];

static const long NTEST = 200;

static rh_sim *new_sim(long n, const char *mass)
{
    rh_params p;
    rh_params_default(&p);
    p.n = n;
    p.phi = 0.8;
    p.seed = 3;
    char why[256];
    if (mass && rh_params_set(&p, "mass", mass, why, sizeof why) < 0) return NULL;
    rh_sim *s;
    if (rh_sim_new(&s, &p, why, sizeof why) < 0) return NULL;
    return s;
}

static char *path_of(const char *name)
{
    static char buf[8][512];
    static int k;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
    return buf[k];
}

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long sz = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)sz + 1);
    if (b && fread(b, 1, (size_t)sz, f) != (size_t)sz) {
        free(b);
        b = NULL;
    }
    fclose(f);
    if (b) b[sz] = '\0', *len = (size_t)sz;
    return b;
}

static void spit(const char *path, const char *data, size_t len)
{
    FILE *f = fopen(path, "wb");
    if (!f) return;
    fwrite(data, 1, len, f);
    fclose(f);
}

/* Per-tag copies of the particles, for comparisons across samples. */
typedef struct {
    long n;
    double L, offset;
    double *x, *y, *vx, *vy, *w, *rad;
} snap_t;

static void snap(const rh_sim *s, snap_t *o)
{
    rh_view v;
    rh_sim_view(s, &v);
    o->n = v.n, o->L = v.L, o->offset = v.offset;
    double **a[] = {&o->x, &o->y, &o->vx, &o->vy, &o->w, &o->rad};
    for (int k = 0; k < 6; k++)
        *a[k] = calloc((size_t)v.n, sizeof(double));
    for (long i = 0; i < v.n; i++) {
        long t = v.tag[i];
        if (t < 0 || t >= v.n) continue;
        o->x[t] = v.x[i], o->y[t] = v.y[i], o->vx[t] = v.vx[i], o->vy[t] = v.vy[i];
        o->w[t] = v.w[i], o->rad[t] = v.rad[i];
    }
}

static void snap_free(snap_t *o)
{
    free(o->x), free(o->y), free(o->vx), free(o->vy), free(o->w), free(o->rad);
}

static int snap_same(const snap_t *a, const snap_t *b)
{
    if (a->n != b->n || a->L != b->L || a->offset != b->offset) return 0;
    size_t bytes = (size_t)a->n * sizeof(double);
    return !memcmp(a->x, b->x, bytes) && !memcmp(a->y, b->y, bytes) &&
           !memcmp(a->vx, b->vx, bytes) && !memcmp(a->vy, b->vy, bytes) &&
           !memcmp(a->w, b->w, bytes) && !memcmp(a->rad, b->rad, bytes);
}

/* A prepared sample with non-trivial velocities and spins, at zero image offset. */
static rh_sim *moving_sample(void)
{
    rh_sim *s = new_sim(NTEST, NULL);
    char why[256];
    if (!s || rh_sim_prepare(s, why, sizeof why) < 0) return NULL;
    rh_view v;
    rh_sim_view(s, &v);
    long n = v.n;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *r = malloc(n * sizeof *r);
    double *vx = malloc(n * sizeof *vx), *vy = malloc(n * sizeof *vy), *w = malloc(n * sizeof *w);
    uint64_t st = 12345;
    for (long k = 0; k < n; k++) { /* by tag: tag 0 small, tag 1 large (the preparation's mix) */
        long i = -1;
        for (long j = 0; j < n; j++)
            if (v.tag[j] == k) i = j;
        if (i < 0) return NULL;
        x[k] = v.x[i], y[k] = v.y[i], r[k] = v.rad[i];
        st = st * 6364136223846793005ULL + 1442695040888963407ULL;
        vx[k] = ((double)(st >> 11) / 9007199254740992.0 - 0.5) * 1e-2;
        st = st * 6364136223846793005ULL + 1442695040888963407ULL;
        vy[k] = ((double)(st >> 11) / 9007199254740992.0 - 0.5) * 1e-2;
        st = st * 6364136223846793005ULL + 1442695040888963407ULL;
        w[k] = ((double)(st >> 11) / 9007199254740992.0 - 0.5) * 1e-2;
    }
    int rc = rh_sim_set_configuration(s, v.L, x, y, r, vx, vy, w, why, sizeof why);
    free(x), free(y), free(r), free(vx), free(vy), free(w);
    if (rc < 0) return NULL;
    /* move a little at zero rate: contacts, spins and wraps, the offset stays zero */
    for (int k = 0; k < 50; k++)
        if (rh_sim_step(s) < 0) return NULL;
    return s;
}

static void test_round_trip(void)
{
    char why[512] = "";
    rh_sim *a = moving_sample();
    CHECK(a != NULL, "a prepared sample with velocities and spins");
    if (!a) return;
    int rc = rh_lammps_write(a, path_of("a.data"), why, sizeof why);
    CHECK(rc == 0, "rh_lammps_write succeeds");
    struct stat st;
    CHECK(stat(path_of("a.data"), &st) == 0 && (st.st_mode & 0777) == 0644,
          "the data file is there, mode 0644");
    /* no temporary left behind */
    char cmd[600];
    snprintf(cmd, sizeof cmd, "ls %s | grep -q tmp", dir);
    CHECK(system(cmd) != 0, "no temporary file left beside it");

    rh_sim *b = new_sim(NTEST, NULL);
    rc = rh_lammps_read(b, path_of("a.data"), why, sizeof why);
    CHECK(rc == 0, "rh_lammps_read reads it back");
    if (rc) printf("     %s\n", why);
    snap_t sa, sb;
    snap(a, &sa);
    snap(b, &sb);
    CHECK(sa.L == sb.L, "box side bit-identical");
    CHECK(snap_same(&sa, &sb), "positions, velocities, spins, radii bit-identical by tag");
    CHECK(rh_sim_prepared(b), "the sample read is prepared");
    snap_free(&sa);
    snap_free(&sb);

    /* and once more: the second write equals the first below the title line */
    rc = rh_lammps_write(b, path_of("b.data"), why, sizeof why);
    size_t la, lb;
    char *fa = slurp(path_of("a.data"), &la), *fb = slurp(path_of("b.data"), &lb);
    const char *ba = fa ? strchr(fa, '\n') : NULL, *bb = fb ? strchr(fb, '\n') : NULL;
    CHECK(rc == 0 && ba && bb && strcmp(ba, bb) == 0, "write(read(write(s))) equals write(s)");
    free(fa);
    free(fb);

    /* the density column is per sphere volume: 0.75 rho / R for disc masses */
    fa = slurp(path_of("a.data"), &la);
    CHECK(fa && strstr(fa, " 1 1 1.5 ") && strstr(fa, " 2 1.3999999999999999 1.0714285714285714 "),
          "density column: 1.5 (R=0.5) and 1.0714285714285714 (R=0.7) for disc masses");
    CHECK(fa && strstr(fa, "Atoms # sphere") && strstr(fa, "\nVelocities\n") &&
              strstr(fa, "-0.5 0.5 zlo zhi") && strstr(fa, " 0 0 xy xz yz"),
          "layout: Atoms # sphere, Velocities, thin z slab, tilt line");
    free(fa);

    /* a wrong atom count and wrong masses are refused, with what to do */
    rh_sim *c = new_sim(NTEST / 2, NULL);
    rc = rh_lammps_read(c, path_of("a.data"), why, sizeof why);
    CHECK(rc == RH_EINVAL && strstr(why, "holds 200 atoms"),
          "atom count mismatch: RH_EINVAL, 'holds 200 atoms'");
    long nat = 0;
    CHECK(rh_lammps_atoms(path_of("a.data"), &nat, why, sizeof why) == 0 && nat == NTEST,
          "rh_lammps_atoms: N from the header");
    rh_sim_free(c);
    c = new_sim(NTEST, "sphere");
    rc = rh_lammps_read(c, path_of("a.data"), why, sizeof why);
    CHECK(rc == RH_EINVAL && strstr(why, "mass=disc"),
          "disc masses into a mass=sphere sample: refused, hint mass=disc");
    rh_sim_free(c);

    /* sphere masses round-trip too (density column = rho) */
    c = new_sim(NTEST, "sphere");
    rc = c ? rh_sim_prepare(c, why, sizeof why) : -1;
    rc = rc ? rc : rh_lammps_write(c, path_of("s.data"), why, sizeof why);
    rh_sim *d = new_sim(NTEST, "sphere");
    rc = rc ? rc : rh_lammps_read(d, path_of("s.data"), why, sizeof why);
    CHECK(rc == 0, "mass=sphere round trip");
    rh_sim_free(c);
    rh_sim_free(d);

    /* a sheared sample: the tilt is the offset mapped into [-L/2, L/2), the reader refuses */
    rh_sim_set_rate(a, 0.05, why, sizeof why);
    for (int k = 0; k < 200; k++)
        rh_sim_step(a);
    rh_view v;
    rh_sim_view(a, &v);
    rc = rh_lammps_write(a, path_of("t.data"), why, sizeof why);
    fa = slurp(path_of("t.data"), &la);
    double xy = NAN;
    const char *tl = fa ? strstr(fa, " 0 0 xy xz yz") : NULL;
    if (tl) {
        const char *b0 = tl;
        while (b0 > fa && b0[-1] != '\n')
            b0--;
        xy = strtod(b0, NULL);
    }
    double want = v.offset >= 0.5 * v.L ? v.offset - v.L : v.offset;
    CHECK(rc == 0 && v.offset != 0.0 && xy == want, "tilt xy = offset mapped into [-L/2, L/2)");
    int inside = 1;
    if (fa) { /* every atom inside LAMMPS's parallelogram */
        const char *p = strstr(fa, "Atoms # sphere\n\n");
        p = p ? p + 16 : NULL;
        for (long k = 0; p && k < v.n; k++) {
            long id;
            int type;
            double dd, rho, x, y;
            if (sscanf(p, "%ld %d %lf %lf %lf %lf", &id, &type, &dd, &rho, &x, &y) != 6) {
                inside = 0;
                break;
            }
            double lx = x - xy * y / v.L;
            if (lx < -1e-12 || lx >= v.L + 1e-12) inside = 0;
            p = strchr(p, '\n');
            p = p ? p + 1 : NULL;
        }
    }
    CHECK(inside, "sheared sample: atoms written inside the tilted box");
    free(fa);
    c = new_sim(NTEST, NULL);
    rh_sim_set_rate(c, 0.05, why, sizeof why);
    rc = rh_lammps_read(c, path_of("t.data"), why, sizeof why);
    rh_view cv;
    rh_sim_view(c, &cv);
    CHECK(rc == 0 && fabs(cv.offset - v.offset) <= 1e-12 * v.L && cv.offset >= 0 &&
              cv.offset < cv.L,
          "a tilted box is read: the offset is the tilt, back in [0, L)");
    rh_sim_free(c);

    /* an unprepared sample has nothing to write; an unwritable path is an I/O error */
    c = new_sim(NTEST, NULL);
    CHECK(rh_lammps_write(c, path_of("u.data"), why, sizeof why) == RH_ESTATE,
          "write of an unprepared sample: RH_ESTATE");
    CHECK(rh_lammps_write(a, "/nonexistent-dir/x.data", why, sizeof why) == RH_EIO && why[0],
          "write into a missing folder: RH_EIO with a message");
    rh_sim_free(c);
    rh_sim_free(a);
    rh_sim_free(b);
}

/* Reads text through a file; returns the code and leaves the message in why. */
static int read_text(rh_sim *s, const char *text, size_t len, char *why, size_t whylen)
{
    const char *p = path_of("x.data");
    spit(p, text, len);
    why[0] = '\0';
    return rh_lammps_read(s, p, why, whylen);
}

/* A small valid file (2 atoms would be too few for the box rules: use the real sample's
 * file and edit it) */
static char *base_file(size_t *len)
{
    return slurp(path_of("a.data"), len);
}

static char *replace(const char *src, const char *from, const char *to)
{
    const char *at = strstr(src, from);
    if (!at) return NULL;
    size_t a = (size_t)(at - src), fl = strlen(from), tl = strlen(to), sl = strlen(src);
    char *o = malloc(sl - fl + tl + 1);
    memcpy(o, src, a);
    memcpy(o + a, to, tl);
    memcpy(o + a + tl, at + fl, sl - a - fl + 1);
    return o;
}

static void test_refusals(void)
{
    char why[512];
    size_t len;
    char *base = base_file(&len);
    CHECK(base != NULL, "the round-trip file is there for the refusal tests");
    if (!base) return;
    rh_sim *s = new_sim(NTEST, NULL);
    rh_sim_prepare(s, why, sizeof why);
    snap_t s0;
    snap(s, &s0);
    int all_clean = 1;

    CHECK(read_text(s, base, len, why, sizeof why) == 0, "the unedited file reads");
    rh_sim_prepare(s, why, sizeof why);

    struct {
        const char *from, *to, *what;
        int code;
    } edits[] = {
        {"200 atoms", "201 atoms", "header count above the atoms", RH_EINVAL},
        {"200 atoms", "199 atoms", "header count below the atoms (wrong n)", RH_EINVAL},
        {"2 atom types", "1 atom types", "an atom type beyond the header's count", RH_EINVAL},
        {"2 atom types", "2 atom types\n2 atom types", "a header line twice", RH_EINVAL},
        {"2 atom types", "2 atom types\n3 bonds", "molecular topology", RH_EINVAL},
        {"2 atom types", "2 atom types\n0 bonds", "0 bonds (accepted)", 0},
        {"2 atom types", "2 atom types\n1 extra bond per atom", "an unknown header line",
         RH_EINVAL},
        {"Atoms # sphere", "Atoms # atomic", "another atom style", RH_EINVAL},
        {"Atoms # sphere", "Atoms", "Atoms without a style comment (accepted)", 0},
        {"-0.5 0.5 zlo zhi", "0.5 1.5 zlo zhi", "a z slab that misses z = 0", RH_EINVAL},
        {"-0.5 0.5 zlo zhi", "", "no z bounds", RH_EINVAL},
        {" 0 0 xy xz yz", " 0.25 0 xy xz yz", "an xz tilt", RH_EINVAL},
        {"0 0 0 xy xz yz", "1.5 0 0 xy xz yz", "an xy tilt (a sheared box, read)", 0},
        {"0 0 0 xy xz yz", "-1e5 0 0 xy xz yz", "an xy tilt of thousands of box lengths",
         RH_EINVAL},
        {"0 0 0 xy xz yz", "0 0 1 xy xz yz", "a yz tilt", RH_EINVAL},
        {"200 atoms", "200000000 atoms", "more atoms than the file can hold", RH_EIO},
        {"0 0 0 xy xz yz", "", "no tilt line (orthogonal box, accepted)", 0},
        {"ylo yhi", "ylo yhi\n", "a blank line in the header (accepted)", 0},
        {"\n1 1 1 1.5 ", "\n1 1 -1 1.5 ", "a negative diameter", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 0 ", "a zero density", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 1.6 ", "a density that disagrees with the masses", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 nan ", "nan", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 inf ", "inf", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 0x1.8p0 ", "a hex float", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 1.5e999 ", "an overflowing number", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 1.5x ", "trailing garbage in a number", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n0 1 1 1.5 ", "atom id 0", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n2 1 1 1.5 ", "a duplicate atom id", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 3 1 1.5 ", "atom type 3 of 2", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 1.5 1 ", "an extra column", RH_EINVAL},
        {" 0\n2 2 ", " 0 0 0 0\n2 2 ", "image flags (accepted, ignored)", 0},
        {" 0\n2 2 ", " 0.5\n2 2 ", "z not 0", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 4 0.375 ", "a radius beyond r_large (range)", RH_ERANGE},
        {"\nVelocities\n\n1 ", "\nVelocities\n\n1 0 ", "a Velocities line with 8 columns",
         RH_EINVAL},
        {"\nVelocities\n", "\nVelocities\n\n1 0 0 0.5 0 0 0\n", "vz not 0 / an extra line",
         RH_EINVAL},
        {"\nVelocities\n", "\nVelocity\n", "a misspelt section", RH_EINVAL},
        {"\nVelocities\n", "\nBonds\n", "a Bonds section", RH_EINVAL},
        {"\nVelocities\n", "\nAtoms # sphere\n", "a second Atoms section", RH_EINVAL},
        {"\nVelocities\n", "\nPair Coeffs # granular\n\n1 x\n2 y\n\nVelocities\n",
         "a Pair Coeffs section (skipped)", 0},
        {"\nVelocities\n", "\nPairIJ Coeffs\n\n1 1 x\n1 2 x\n2 2 x\n\nVelocities\n",
         "a PairIJ Coeffs section (skipped)", 0},
        {"\nVelocities\n", "\nPairIJ Coeffs\n\n1 1 x\n\nVelocities\n",
         "a short PairIJ Coeffs section", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 1.5\001 ", "a control byte", RH_EINVAL},
        {"\n1 1 1 1.5 ", "\n1 1 1 1.5\xc3\xa9 ", "a UTF-8 byte", RH_EINVAL},
    };
    for (size_t k = 0; k < sizeof edits / sizeof *edits; k++) {
        char *t = replace(base, edits[k].from, edits[k].to);
        if (!t) {
            CHECK(0, "%s", edits[k].what);
            continue;
        }
        snap_t a0;
        snap(s, &a0);
        int rc = read_text(s, t, strlen(t), why, sizeof why);
        char what[256];
        snprintf(what, sizeof what, "%s: %s", edits[k].what,
                 edits[k].code == 0 ? "read" : rh_err_word(edits[k].code));
        CHECK(rc == edits[k].code && (rc == 0 || why[0]), "%s", what);
        if (rc != edits[k].code) printf("     got %d: %s\n", rc, why);
        if (rc < 0) {
            snap_t a1;
            snap(s, &a1);
            all_clean &= snap_same(&a0, &a1);
            snap_free(&a1);
        } else {
            rh_sim_prepare(s, why, sizeof why);
        }
        snap_free(&a0);
        free(t);
    }
    /* a non-square box (and the atoms still inside it) */
    {
        char *t = replace(base, " ylo yhi", " ylo yhi");
        const char *yl = t ? strstr(t, " ylo yhi") : NULL;
        if (yl) {
            char *b0 = (char *)yl;
            while (b0 > t && b0[-1] != '\n')
                b0--;
            char line[128];
            double lo, hi;
            sscanf(b0, "%lf %lf", &lo, &hi);
            snprintf(line, sizeof line, "0 %.17g ylo yhi", hi * 1.01);
            char old[128];
            snprintf(old, sizeof old, "%.*s", (int)(yl - b0 + 8), b0);
            char *u = replace(t, old, line);
            int rc = u ? read_text(s, u, strlen(u), why, sizeof why) : -100;
            CHECK(rc == RH_EINVAL && strstr(why, "square"), "a non-square box: RH_EINVAL");
            free(u);
        }
        free(t);
    }

    /* hand-written garbage */
    const char *garbage[] = {
        "",
        "just a title\n",
        "title\n\n200 atoms\n",
        "title\n\n200 atoms\n2 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms\n\n",
        "title\n\nAtoms\n\n1 1 1 1.5 0 0 0\n",
        "title\n\n200 atoms\n2 atom types\n0 20 xlo xhi\n0 20 ylo yhi\n-0.5 0.5 zlo "
        "zhi\n\nVelocities\n\n",
        "title\n\n-200 atoms\n",
        "title\n\n99999999999999999999999 atoms\n",
        "title\n\n200 atoms\n2 atom types\n1 0 xlo xhi\n",
        "title\n\n200 atoms\n2 atom types\n0 1 xlo yhi\n",
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n200\n",
        "<?xml version=\"1.0\"?>\n<data/>\n",
        "\x89HDF\r\n\x1a\n\0\0\0\0\0\0\0\0",
    };
    for (size_t k = 0; k < sizeof garbage / sizeof *garbage; k++) {
        size_t gl = strlen(garbage[k]);
        if (k == sizeof garbage / sizeof *garbage - 1) gl = 16;
        snap_t a0, a1;
        snap(s, &a0);
        int rc = read_text(s, garbage[k], gl, why, sizeof why);
        snap(s, &a1);
        char what[96];
        snprintf(what, sizeof what, "garbage file %zu refused with a message", k);
        CHECK((rc == RH_EINVAL || rc == RH_EIO) && why[0], "%s", what);
        if (!(rc == RH_EINVAL || rc == RH_EIO)) printf("     got %d: %s\n", rc, why);
        all_clean &= snap_same(&a0, &a1);
        snap_free(&a0);
        snap_free(&a1);
    }
    /* a line that never ends */
    {
        size_t gl = 100000;
        char *g = malloc(gl);
        memcpy(g, "title\n", 6);
        memset(g + 6, '1', gl - 6);
        int rc = read_text(s, g, gl, why, sizeof why);
        CHECK(rc == RH_EINVAL && strstr(why, "longer"), "an overlong line: RH_EINVAL");
        free(g);
    }
    /* CRLF line ends are fine */
    {
        size_t cl = 0;
        char *c = malloc(2 * len + 1);
        for (size_t i = 0; i < len; i++) {
            if (base[i] == '\n') c[cl++] = '\r';
            c[cl++] = base[i];
        }
        int rc = read_text(s, c, cl, why, sizeof why);
        CHECK(rc == 0, "CRLF line ends: read");
        free(c);
        rh_sim_prepare(s, why, sizeof why);
    }
    /* files that do not exist or are folders */
    CHECK(rh_lammps_read(s, path_of("missing.data"), why, sizeof why) == RH_EIO &&
              strstr(why, "cannot open"),
          "a missing file: RH_EIO");
    CHECK(rh_lammps_read(s, dir, why, sizeof why) == RH_EIO, "a folder: RH_EIO");

    /* every truncation refused, except the ones that leave a valid file without the
     * Velocities section, or cut only the last number of the last line */
    {
        const char *vel = strstr(base, "\n\nVelocities");
        size_t okfrom = (size_t)(vel - base), okto = okfrom + 2;
        size_t last = len - 1;
        while (last > 0 && base[last - 1] != '\n')
            last--;
        /* inside the last line only its last number can be cut without notice */
        size_t last_num = len - 1;
        while (last_num > 0 && base[last_num - 1] != ' ')
            last_num--;
        long bad_ok = 0, tried = 0, crash = 0;
        for (size_t cut = 0; cut < len; cut += (cut < 600 || cut + 600 > len) ? 1 : 7) {
            if (cut > last_num) continue;
            int rc = read_text(s, base, cut, why, sizeof why);
            tried++;
            int allowed = (cut >= okfrom && cut <= okto) || cut >= last_num;
            if (rc == 0 && !allowed) bad_ok++;
            if (rc != 0 && rc != RH_EIO && rc != RH_EINVAL) crash++;
            if (rc == 0) rh_sim_prepare(s, why, sizeof why);
        }
        char what[128];
        snprintf(what, sizeof what,
                 "%ld truncations: all refused (RH_EIO/RH_EINVAL) but the valid prefixes", tried);
        CHECK(bad_ok == 0 && crash == 0, "%s", what);
        if (bad_ok || crash) printf("     %ld accepted, %ld odd codes\n", bad_ok, crash);
    }
    /* random byte damage: refused or (when it hit a digit) read; never anything else */
    {
        uint64_t st = 99;
        long odd = 0, refused = 0;
        char *t = malloc(len + 1);
        for (int k = 0; k < 300; k++) {
            memcpy(t, base, len + 1);
            for (int m = 0; m < 3; m++) {
                st = st * 6364136223846793005ULL + 1442695040888963407ULL;
                size_t at = (size_t)(st >> 33) % len;
                st = st * 6364136223846793005ULL + 1442695040888963407ULL;
                t[at] = (char)(st >> 56);
            }
            int rc = read_text(s, t, len, why, sizeof why);
            if (rc == 0 || rc == RH_ERANGE)
                rh_sim_prepare(s, why, sizeof why);
            else if (rc == RH_EINVAL || rc == RH_EIO)
                refused++;
            else
                odd++;
        }
        free(t);
        char what[128];
        snprintf(what, sizeof what, "300 randomly damaged files: %ld refused, none crashed or odd",
                 refused);
        CHECK(odd == 0 && refused > 200, "%s", what);
    }
    CHECK(all_clean, "every refused read left the sample as it was");
    snap_free(&s0);
    rh_sim_free(s);
    free(base);
}

/* LAMMPS's own write_data output parses, and holds the same configuration. */
static void test_lammps_written(void)
{
    if (system("command -v lmp >/dev/null 2>&1") != 0) {
        printf("skip LAMMPS-written file: lmp is not installed (apt-get install lammps)\n");
        return;
    }
    char why[512], cmd[2048];
    FILE *f = fopen(path_of("in.w"), "w");
    if (!f) {
        CHECK(0, "writing a LAMMPS input");
        return;
    }
    fprintf(f,
            "units lj\ndimension 2\natom_style sphere\nboundary p p p\ncomm_modify vel yes\n"
            "read_data %s\nset group all density/disc 1.0\n"
            "pair_style granular\n"
            "pair_coeff * * hooke 1 0.1 tangential linear_history 0.2857142857142857 0 1 "
            "damping velocity\n"
            "write_data %s\n",
            path_of("a.data"), path_of("lmp.data"));
    fclose(f);
    snprintf(cmd, sizeof cmd,
             "cd %s && lmp -in in.w -log none -screen none -nocite >/dev/null 2>&1", dir);
    int rc = system(cmd);
    CHECK(rc == 0, "lmp read our file and wrote its own (write_data)");
    if (rc) return;
    rh_sim *a = new_sim(NTEST, NULL), *b = new_sim(NTEST, NULL);
    CHECK(rh_lammps_read(a, path_of("a.data"), why, sizeof why) == 0, "ours reads");
    rc = rh_lammps_read(b, path_of("lmp.data"), why, sizeof why);
    CHECK(rc == 0, "LAMMPS's write_data file reads");
    if (rc) printf("     %s\n", why);
    snap_t sa, sb;
    snap(a, &sa);
    snap(b, &sb);
    double dx = 0, dv = 0;
    int same_r = 1;
    for (long i = 0; i < sa.n; i++) {
        dx = fmax(dx, fmax(fabs(sa.x[i] - sb.x[i]), fabs(sa.y[i] - sb.y[i])));
        dv = fmax(dv, fmax(fabs(sa.vx[i] - sb.vx[i]),
                           fmax(fabs(sa.vy[i] - sb.vy[i]), fabs(sa.w[i] - sb.w[i]))));
        same_r &= sa.rad[i] == sb.rad[i];
    }
    /* LAMMPS writes 16 significant digits and moves positions by an ulp (box -> lamda -> box) */
    CHECK(fabs(sa.L - sb.L) <= 1e-14 * sa.L && dx <= 1e-13 * sa.L && dv <= 1e-15 && same_r,
          "same box, positions (to 1e-13 L), velocities, spins, radii");
    if (!(dx <= 1e-13 * sa.L && dv <= 1e-15)) printf("     dx %.3g dv %.3g\n", dx, dv);
    snap_free(&sa);
    snap_free(&sb);
    rh_sim_free(a);
    rh_sim_free(b);
}

/* A sheared state goes out and comes back: the offset from the tilt, the positions, and the
 * stress of the next steps as the original's.  mu = 0: a data file holds no tangential
 * springs, with friction the import restarts them at zero and the stress dips. */
static void test_sheared(void)
{
    char why[256];
    rh_sim *a = new_sim(NTEST, NULL), *b = new_sim(NTEST, NULL), *z = new_sim(NTEST, NULL);
    int rc = a && b && z ? 0 : -1;
    rh_sim *all[3] = {a, b, z};
    for (int k = 0; k < 3 && rc == 0; k++) {
        rc = rh_sim_set_param(all[k], "mu", "0", why, sizeof why);
        rc = rc ? rc : rh_sim_set_rate(all[k], 0.02, why, sizeof why);
    }
    rc = rc ? rc : rh_sim_prepare(a, why, sizeof why);
    for (int k = 0; rc == 0 && k < 1500; k++)
        rc = rh_sim_step(a); /* strain 0.3: offset > L/4 */
    rc = rc ? rc : rh_lammps_write(a, path_of("sh.data"), why, sizeof why);
    rc = rc ? rc : rh_lammps_read(b, path_of("sh.data"), why, sizeof why);
    CHECK(rc == 0, "sheared state: export and import");
    if (rc != 0) {
        printf("     %s\n", why);
        for (int k = 0; k < 3; k++)
            rh_sim_free(all[k]);
        return;
    }
    snap_t sa, sb;
    snap(a, &sa);
    snap(b, &sb);
    double dpos = 0, dvel = 0;
    for (long t = 0; t < sa.n; t++) {
        double dx = fabs(sa.x[t] - sb.x[t]);
        if (dx > 0.5 * sa.L) dx = sa.L - dx; /* the same point an image apart in x */
        dpos = fmax(dpos, fmax(dx, fabs(sa.y[t] - sb.y[t])));
        dvel = fmax(dvel, fmax(fabs(sa.vx[t] - sb.vx[t]), fabs(sa.w[t] - sb.w[t])));
        dvel = fmax(dvel, fabs(sa.vy[t] - sb.vy[t]));
    }
    printf("     offset %.17g -> %.17g (L %.6g), max |dr| %.3g, max |dv| %.3g\n", sa.offset,
           sb.offset, sa.L, dpos, dvel);
    CHECK(sa.offset > 0.1 * sa.L && fabs(sa.offset - sb.offset) <= 1e-12 * sa.L,
          "sheared state: the offset comes back (to 1e-12 L)");
    CHECK(dpos <= 1e-12 * sa.L && dvel == 0.0,
          "sheared state: positions to 1e-12 L, velocities exact");
    /* the same configuration at zero offset: what import did before, a jump in the stress */
    {
        rh_view v;
        rh_sim_view(b, &v);
        double *r = calloc((size_t)v.n, sizeof *r), *x = calloc((size_t)v.n, sizeof *x);
        double *y = calloc((size_t)v.n, sizeof *y), *vx = calloc((size_t)v.n, sizeof *vx);
        double *vy = calloc((size_t)v.n, sizeof *vy), *w = calloc((size_t)v.n, sizeof *w);
        for (long i = 0; r && x && y && vx && vy && w && i < v.n; i++)
            r[i] = v.rad[i], x[i] = v.x[i], y[i] = v.y[i], vx[i] = v.vx[i], vy[i] = v.vy[i],
            w[i] = v.w[i];
        rc = rh_sim_set_configuration(z, v.L, x, y, r, vx, vy, w, why, sizeof why);
        free(r), free(x), free(y), free(vx), free(vy), free(w);
    }
    /* the next steps: the original goes on with its forces of the last step (dashpots at the
     * predicted velocity), the import starts from a setup at v(t): they part by O(dt) in the
     * first kick of the dashpots (measured: 2e-9 of the stress scale over 50 steps, N=200,
     * gdot=0.02), far below the stress itself */
    double worst = 0, scale = 0, zworst = 0;
    for (int k = 0; k < 50 && rc == 0; k++) {
        rc = rh_sim_step(a);
        rc = rc ? rc : rh_sim_step(b);
        if (rc == 0 && rh_sim_step(z) < 0) zworst = INFINITY;
        if (rc) break;
        const rh_obs *oa = rh_sim_obs(a), *ob = rh_sim_obs(b), *oz = rh_sim_obs(z);
        scale = fmax(scale, fmax(fabs(oa->sxy), fabs(oa->p)));
        worst = fmax(worst, fmax(fabs(oa->sxy - ob->sxy), fabs(oa->p - ob->p)));
        zworst = fmax(zworst, fabs(oa->p - oz->p));
    }
    printf(
        "     next 50 steps: max |d sxy|, |d p| %.3g of a stress scale %.3g; at zero offset %.3g\n",
        worst, scale, zworst);
    CHECK(rc == 0 && scale > 0 && worst <= 1e-6 * scale,
          "sheared state: the next 50 steps' stress as the original's (to 1e-6 of its scale)");
    CHECK(zworst > 1e-2 * scale, "control: the same file at zero offset jumps (the test can fail)");
    /* lees=lammps: the step's forces see the offset of t (fix deform moves the tilt at the
     * end of the step), lees=now that of t+dt; both end the step at the offset of t+dt */
    rh_sim *now = new_sim(NTEST, NULL), *lag = new_sim(NTEST, NULL);
    rc = now && lag ? 0 : -1;
    rh_sim *two[2] = {now, lag};
    for (int k = 0; k < 2 && rc == 0; k++) {
        rc = rh_sim_set_param(two[k], "mu", "0", why, sizeof why);
        rc = rc ? rc : rh_sim_set_param(two[k], "lees", k ? "lammps" : "now", why, sizeof why);
        rc = rc ? rc : rh_sim_set_rate(two[k], 0.02, why, sizeof why);
        rc = rc ? rc : rh_lammps_read(two[k], path_of("sh.data"), why, sizeof why);
        rc = rc ? rc : rh_sim_step(two[k]);
    }
    if (rc == 0) {
        const rh_obs *on = rh_sim_obs(now), *ol = rh_sim_obs(lag);
        printf("     one step from the file: sxy %.17g (lees=now) %.17g (lees=lammps)\n", on->sxy,
               ol->sxy);
        CHECK(on->offset == ol->offset && fabs(on->sxy - ol->sxy) > 1e-3 * fabs(on->sxy),
              "lees=lammps: the same offset after the step, another stress (the lagged images)");
    } else {
        CHECK(0, "lees=now and lees=lammps samples from the file");
    }
    rh_sim_free(now);
    rh_sim_free(lag);
    snap_free(&sa);
    snap_free(&sb);
    for (int k = 0; k < 3; k++)
        rh_sim_free(all[k]);
}

static const tu_case cases[] = {TU_CASE(test_round_trip),
                                TU_CASE(test_refusals),
                                TU_CASE(test_lammps_written),
                                TU_CASE(test_sheared),
                                {0}};

int main(int argc, char **argv)
{
    snprintf(dir, sizeof dir, "/tmp/test_lammps_data.XXXXXX");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    int rc = tu_main(argc, argv, cases);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) printf("note: could not remove %s\n", dir);
    return rc;
}
