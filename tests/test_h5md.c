/* The H5MD recorder: the layout (groups, attributes, shapes, units, chunking, what h5dump
 * makes of it), the recorded values against an independent rerun of the same sample, and
 * the crash guarantee: a child process records and is killed with SIGKILL at random
 * moments; every sample up to its last completed batch must be in the file, intact. */
#include <hdf5.h>

#include <errno.h>
#include <math.h>
#include <pwd.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "error.h"
#include "h5md.h"
#include "sim.h"
#include "test_sample.h"
#include "testutil.h"

#define N     300
#define EVERY 5

static char dir[512];

static rh_sim *make(void)
{
    rh_params p;
    rh_params_default(&p);
    p.n = N;
    p.phi = 0.8;
    p.seed = 11;
    char why[256];
    rh_sim *s = ts_make_p(&p, why, sizeof why);
    if (!s || rh_sim_set_rate(s, 1e-3, why, sizeof why) < 0) {
        printf("cannot make a sample: %s\n", why);
        exit(1);
    }
    return s;
}

/* ---- reading helpers ---- */

static int dims_of(hid_t f, const char *path, hsize_t *dims)
{
    hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
    if (d < 0) return -1;
    hid_t sp = H5Dget_space(d);
    int rank = H5Sget_simple_extent_ndims(sp);
    H5Sget_simple_extent_dims(sp, dims, NULL);
    H5Sclose(sp);
    H5Dclose(d);
    return rank;
}

static int read_all(hid_t f, const char *path, hid_t mtype, void *buf)
{
    hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
    if (d < 0) return -1;
    int rc = H5Dread(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0 ? -1 : 0;
    H5Dclose(d);
    return rc;
}

/* The first `rows` rows of a dataset whose first dimension may be longer. */
static int read_rows(hid_t f, const char *path, hid_t mtype, hsize_t rows, void *buf)
{
    hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
    if (d < 0) return -1;
    hid_t fs = H5Dget_space(d);
    hsize_t dims[3], start[3] = {0, 0, 0};
    int rank = H5Sget_simple_extent_ndims(fs);
    H5Sget_simple_extent_dims(fs, dims, NULL);
    if (rows > dims[0]) {
        H5Sclose(fs);
        H5Dclose(d);
        return -1;
    }
    dims[0] = rows;
    hid_t ms = H5Screate_simple(rank, dims, NULL);
    int rc = H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, dims, NULL) < 0 ||
                     H5Dread(d, mtype, ms, fs, H5P_DEFAULT, buf) < 0
                 ? -1
                 : 0;
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dclose(d);
    return rc;
}

static int attr_str(hid_t f, const char *obj, const char *name, char *buf, size_t cap)
{
    if (H5Aexists_by_name(f, obj, name, H5P_DEFAULT) <= 0) return -1;
    hid_t a = H5Aopen_by_name(f, obj, name, H5P_DEFAULT, H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    size_t sz = H5Tget_size(t);
    hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, sz);
    char *tmp = calloc(sz + 1, 1);
    int rc = sz < cap && H5Aread(a, mt, tmp) >= 0 ? 0 : -1;
    if (rc == 0) snprintf(buf, cap, "%s", tmp);
    free(tmp);
    H5Tclose(mt);
    H5Tclose(t);
    H5Aclose(a);
    return rc;
}

static int attr_ints(hid_t f, const char *obj, const char *name, int *v, int n)
{
    if (H5Aexists_by_name(f, obj, name, H5P_DEFAULT) <= 0) return -1;
    hid_t a = H5Aopen_by_name(f, obj, name, H5P_DEFAULT, H5P_DEFAULT);
    hid_t sp = H5Aget_space(a);
    hssize_t cnt = H5Sget_simple_extent_npoints(sp);
    int rc = cnt == n && H5Aread(a, H5T_NATIVE_INT, v) >= 0 ? 0 : -1;
    H5Sclose(sp);
    H5Aclose(a);
    return rc;
}

/* ---- the samples of a rerun, to compare against ---- */

typedef struct ref {
    long T;
    long *step;
    double *time, *sxy, *ekin, *offset, *pos, *vel, *omega;
    long *ncontact;
} ref;

/* Reruns the sample for T samples (one every EVERY steps), keeping what the recorder keeps. */
static void rerun(ref *r, long T)
{
    r->T = T;
    r->step = calloc((size_t)T, sizeof *r->step);
    r->ncontact = calloc((size_t)T, sizeof *r->ncontact);
    r->time = calloc((size_t)T, sizeof(double));
    r->sxy = calloc((size_t)T, sizeof(double));
    r->ekin = calloc((size_t)T, sizeof(double));
    r->offset = calloc((size_t)T, sizeof(double));
    r->pos = calloc((size_t)T * N * 2, sizeof(double));
    r->vel = calloc((size_t)T * N * 2, sizeof(double));
    r->omega = calloc((size_t)T * N, sizeof(double));
    rh_sim *s = make();
    long t = 0;
    while (t < T) {
        rh_sim_step(s);
        const rh_obs *o = rh_sim_obs(s);
        if (o->step % EVERY) continue;
        rh_view v;
        rh_sim_view(s, &v);
        r->step[t] = o->step, r->time[t] = o->time, r->sxy[t] = o->sxy, r->ekin[t] = o->ekin;
        r->offset[t] = o->offset, r->ncontact[t] = o->ncontact;
        for (long i = 0; i < N; i++) {
            long g = v.tag[i];
            r->pos[(t * N + g) * 2] = v.x[i], r->pos[(t * N + g) * 2 + 1] = v.y[i];
            r->vel[(t * N + g) * 2] = v.vx[i], r->vel[(t * N + g) * 2 + 1] = v.vy[i];
            r->omega[t * N + g] = v.w[i];
        }
        t++;
    }
    rh_sim_free(s);
}

static void ref_free(ref *r)
{
    free(r->step), free(r->ncontact), free(r->time), free(r->sxy), free(r->ekin);
    free(r->offset), free(r->pos), free(r->vel), free(r->omega);
}

/* The first T samples of the open file equal the rerun, bit for bit.  Returns NULL or the
 * name of the first dataset that differs. */
static const char *compare(hid_t f, const ref *r, long T, int particles)
{
    size_t t = (size_t)T;
    long *l = calloc(t, sizeof *l);
    double *d = calloc(t * N * 2, sizeof *d);
    const char *bad = NULL;
#define CMP(path, mt, buf, want, cnt)                                                              \
    if (!bad && (read_rows(f, path, mt, (hsize_t)T, buf) < 0 ||                                    \
                 memcmp(buf, want, (cnt) * sizeof *(want)) != 0))                                  \
    bad = path
    CMP("observables/strain/step", H5T_NATIVE_LONG, l, r->step, t);
    CMP("particles/all/position/step", H5T_NATIVE_LONG, l, r->step, t);
    CMP("observables/shear_stress/time", H5T_NATIVE_DOUBLE, d, r->time, t);
    CMP("observables/shear_stress/value", H5T_NATIVE_DOUBLE, d, r->sxy, t);
    CMP("observables/energy/kinetic/value", H5T_NATIVE_DOUBLE, d, r->ekin, t);
    CMP("observables/lees_edwards_offset/value", H5T_NATIVE_DOUBLE, d, r->offset, t);
    CMP("observables/contacts/count/value", H5T_NATIVE_LONG, l, r->ncontact, t);
    if (particles) {
        CMP("particles/all/position/value", H5T_NATIVE_DOUBLE, d, r->pos, t * N * 2);
        CMP("particles/all/velocity/value", H5T_NATIVE_DOUBLE, d, r->vel, t * N * 2);
        CMP("particles/all/angular_velocity/value", H5T_NATIVE_DOUBLE, d, r->omega, t * N);
    }
#undef CMP
    free(l);
    free(d);
    return bad;
}

static int have_tool(const char *name)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "command -v %s >/dev/null 2>&1", name);
    return system(cmd) == 0;
}

/* ---- layout ---- */

/* Whether attribute `name` of obj is what H5MD 1.1 asks for a `unit`: a scalar,
 * fixed-length ASCII string. */
static int attr_is_fixed_ascii(hid_t f, const char *obj, const char *name)
{
    if (H5Aexists_by_name(f, obj, name, H5P_DEFAULT) <= 0) return 0;
    hid_t a = H5Aopen_by_name(f, obj, name, H5P_DEFAULT, H5P_DEFAULT);
    hid_t t = H5Aget_type(a), sp = H5Aget_space(a);
    int ok = H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) == 0 &&
             H5Tget_cset(t) == H5T_CSET_ASCII && H5Sget_simple_extent_type(sp) == H5S_SCALAR;
    H5Sclose(sp), H5Tclose(t), H5Aclose(a);
    return ok;
}

/* The sheared box, the images and the species of the layout recording (T samples). */
static void layout_box_species(hid_t f, long T)
{
    double *edges = calloc((size_t)T * 4, sizeof *edges), *off = calloc((size_t)T, sizeof *off);
    int ok = read_all(f, "particles/all/box/edges/value", H5T_NATIVE_DOUBLE, edges) == 0 &&
             read_all(f, "observables/lees_edwards_offset/value", H5T_NATIVE_DOUBLE, off) == 0;
    int tilt = ok, moved = 0;
    for (long t = 0; ok && t < T; t++) {
        const double *e = edges + 4 * t;
        if (!(e[0] > 0 && e[1] == 0 && e[2] == off[t] && e[3] == e[0])) tilt = 0;
        if (t > 0 && off[t] != off[0]) moved = 1;
    }
    CHECK(tilt && moved,
          "box/edges/value[t] = [[L, 0], [offset(t), L]] in all %ld frames, "
          "the tilt moving with the shear (%.6g .. %.6g)",
          T, off[0], off[T - 1]);
    free(edges), free(off);

    /* image: int32, and position + image . edges continuous between frames */
    hid_t ds = H5Dopen2(f, "particles/all/image/value", H5P_DEFAULT), ty = H5Dget_type(ds);
    CHECK(H5Tget_class(ty) == H5T_INTEGER && H5Tget_size(ty) == 4,
          "particles/all/image/value is a 32-bit integer dataset");
    H5Tclose(ty), H5Dclose(ds);
    double *pos = calloc((size_t)T * N * 2, sizeof *pos), *ed = calloc((size_t)T * 4, sizeof *ed);
    int *img = calloc((size_t)T * N * 2, sizeof *img);
    read_all(f, "particles/all/position/value", H5T_NATIVE_DOUBLE, pos);
    read_all(f, "particles/all/image/value", H5T_NATIVE_INT, img);
    read_all(f, "particles/all/box/edges/value", H5T_NATIVE_DOUBLE, ed);
    double jump = 0;
    for (long t = 1; t < T; t++)
        for (long i = 0; i < N; i++) {
            double u[2][2];
            for (int k = 0; k < 2; k++) {
                long tt = t - 1 + k, q = (tt * N + i) * 2;
                const double *e = ed + 4 * tt;
                u[k][0] = pos[q] + img[q] * e[0] + img[q + 1] * e[2];
                u[k][1] = pos[q + 1] + img[q] * e[1] + img[q + 1] * e[3];
            }
            double dx = fabs(u[1][0] - u[0][0]), dy = fabs(u[1][1] - u[0][1]);
            if (dx > jump) jump = dx;
            if (dy > jump) jump = dy;
        }
    CHECK(jump < 0.5,
          "unwrapped positions (position + image . edges) move at most %.3g d "
          "between frames",
          jump);
    free(pos), free(ed), free(img);

    /* species by radius */
    double rad[N];
    int sp[N], sok = read_all(f, "particles/all/radius", H5T_NATIVE_DOUBLE, rad) == 0 &&
                     read_all(f, "particles/all/species", H5T_NATIVE_INT, sp) == 0;
    int small = 0, large = 0;
    for (long i = 0; sok && i < N; i++) {
        if (sp[i] == 0 && rad[i] == 0.5)
            small++;
        else if (sp[i] == 1 && rad[i] == 0.7)
            large++;
        else
            sok = 0;
    }
    CHECK(sok && small > 0 && large > 0 && small + large == N,
          "particles/all/species: 0 for the %d small disks, 1 for the %d large", small, large);

    CHECK(attr_is_fixed_ascii(f, "particles/all/position/value", "unit") &&
              attr_is_fixed_ascii(f, "observables/strain/time", "unit") &&
              attr_is_fixed_ascii(f, "parameters/dt", "unit") &&
              attr_is_fixed_ascii(f, "h5md/author", "name"),
          "unit and author attributes are scalar fixed-length ASCII strings (H5MD 1.1)");
    char u[64] = "";
    int uok = 1;
    static const char *const want[][2] = {{"dt", "tau"},     {"zeta", "k_n tau"}, {"gn", "k_n tau"},
                                          {"gt", "k_n tau"}, {"inertia", "1"},    {"r_small", "d"},
                                          {"density", "rho"}};
    for (size_t k = 0; k < sizeof want / sizeof *want; k++) {
        char path[64];
        snprintf(path, sizeof path, "parameters/%s", want[k][0]);
        if (attr_str(f, path, "unit", u, sizeof u) != 0 || strcmp(u, want[k][1]) != 0) {
            printf("     %s: unit '%s', expected '%s'\n", path, u, want[k][1]);
            uok = 0;
        }
    }
    CHECK(uok, "parameter units: dt in tau, zeta, gn, gt (dashpot=plain) in k_n tau");
}

/* h5md/author/name without a name given and without $USER: the login name, else "unknown". */
static void author_fallback(void)
{
    char path[600], why[256], buf[256] = "";
    snprintf(path, sizeof path, "%s/author.h5", dir);
    rh_sim *s = make();
    rh_h5md_opts o;
    rh_h5md_opts_default(&o);
    const char *user = getenv("USER");
    char *saved = user ? strdup(user) : NULL;
    setenv("USER", "", 1);
    rh_h5md *r;
    int rc = rh_h5md_open(&r, path, s, &o, why, sizeof why);
    if (rc == 0) rc = rh_h5md_close(r, why, sizeof why);
    if (saved)
        setenv("USER", saved, 1);
    else
        unsetenv("USER");
    free(saved);
    struct passwd *pw = getpwuid(getuid());
    const char *want = pw && pw->pw_name && *pw->pw_name ? pw->pw_name : "unknown";
    hid_t f = rc == 0 ? H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT) : H5I_INVALID_HID;
    CHECK(f >= 0 && attr_str(f, "h5md/author", "name", buf, sizeof buf) == 0 &&
              strcmp(buf, want) == 0,
          "author with $USER empty: the login name '%s' (got '%s')", want, buf);
    if (f >= 0) H5Fclose(f);
    rh_sim_free(s);
}

static void layout(void)
{
    char path[600], why[256];
    snprintf(path, sizeof path, "%s/layout.h5", dir);
    rh_sim *s = make();
    rh_h5md_opts o;
    rh_h5md_opts_default(&o);
    o.every = EVERY;
    o.author = "test_h5md";
    CHECK(rh_h5md_parse_what("stress,energy,positions,velocities,contacts", &o.what, why,
                             sizeof why) == 0 &&
              o.what == RH_REC_ALL,
          "what= list parsed");
    unsigned w;
    CHECK(rh_h5md_parse_what("stress,bogus", &w, why, sizeof why) == RH_EINVAL,
          "unknown what= word refused: %s", why);
    CHECK(rh_h5md_parse_what("stress,", &w, why, sizeof why) == RH_EINVAL,
          "trailing comma refused: %s", why);
    int roundtrip = 1;
    for (unsigned bits = 1; bits <= RH_REC_ALL; bits++) {
        char names[128];
        unsigned back = 0;
        if (rh_h5md_parse_what(rh_h5md_what_names(bits, names, sizeof names), &back, why,
                               sizeof why) != 0 ||
            back != bits)
            roundtrip = 0, printf("     %#x -> '%s' -> %#x\n", bits, names, back);
    }
    char cut[8];
    CHECK(roundtrip && strcmp(rh_h5md_what_names(RH_REC_STRESS | RH_REC_CONTACTS, cut, sizeof cut),
                              "stress,") == 0,
          "every what= subset names itself and parses back; a short buffer cuts the names");

    rh_h5md *r;
    int rc = rh_h5md_open(&r, path, s, &o, why, sizeof why);
    CHECK(rc == 0, "recording opened: %s", rc ? why : "ok");
    if (rc) return;
    rh_h5md *r2;
    CHECK(rh_h5md_open(&r2, path, s, &o, why, sizeof why) == RH_EIO,
          "an existing file is not replaced: %s", why);
    rh_h5md_log(r, "set-rate 1e-3");
    rh_h5md_log(r, "record start layout.h5 every=5 what=all");
    const long T = 40;
    for (long i = 0; i < T * EVERY; i++) {
        rh_sim_step(s);
        if (rh_h5md_append(r, s) < 0) break;
        if (i == 100) rh_h5md_log(r, "status");
    }
    CHECK(rh_h5md_samples(r) == T, "%ld samples kept", rh_h5md_samples(r));
    rc = rh_h5md_close(r, why, sizeof why);
    CHECK(rc == 0, "recording closed: %s", rc ? why : "ok");

    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    CHECK(f >= 0, "a closed recording opens with plain H5Fopen");
    if (f < 0) return;
    int v2[2] = {0, 0}, dim = 0;
    char buf[256];
    CHECK(attr_ints(f, "h5md", "version", v2, 2) == 0 && v2[0] == 1 && v2[1] == 1,
          "h5md/version = [1, 1]");
    CHECK(attr_str(f, "h5md/author", "name", buf, sizeof buf) == 0 && strcmp(buf, "test_h5md") == 0,
          "h5md/author/name = %s", buf);
    CHECK(attr_str(f, "h5md/creator", "name", buf, sizeof buf) == 0 && strcmp(buf, "rheod") == 0,
          "h5md/creator/name = rheod");
    CHECK(attr_str(f, "h5md/creator", "version", buf, sizeof buf) == 0 &&
              strcmp(buf, RHEOD_VERSION) == 0,
          "h5md/creator/version = %s", buf);
    CHECK(attr_ints(f, "h5md/modules/units", "version", v2, 2) == 0, "units module declared");
    CHECK(attr_ints(f, "particles/all/box", "dimension", &dim, 1) == 0 && dim == 2,
          "box/dimension = 2");
    {
        hid_t a = H5Aopen_by_name(f, "particles/all/box", "boundary", H5P_DEFAULT, H5P_DEFAULT);
        hid_t t = H5Aget_type(a), sp = H5Aget_space(a);
        size_t sz = H5Tget_size(t);
        char b[2][32] = {{0}};
        int ok = a >= 0 && H5Sget_simple_extent_npoints(sp) == 2 && sz < 32;
        hid_t mt = H5Tcopy(H5T_C_S1);
        H5Tset_size(mt, 32);
        ok = ok && H5Aread(a, mt, b) >= 0 && strcmp(b[0], "periodic") == 0 &&
             strcmp(b[1], "periodic") == 0;
        H5Tclose(mt), H5Tclose(t), H5Sclose(sp), H5Aclose(a);
        CHECK(ok, "box/boundary = [periodic, periodic]");
    }

    struct {
        const char *path;
        int rank;
        hsize_t d1, d2;
        const char *unit;
    } shapes[] = {
        {"particles/all/position/value", 3, N, 2, "d"},
        {"particles/all/velocity/value", 3, N, 2, "d tau-1"},
        {"particles/all/angular_velocity/value", 2, N, 0, "tau-1"},
        {"particles/all/image/value", 3, N, 2, NULL},
        {"particles/all/image/step", 1, 0, 0, NULL},
        {"particles/all/box/edges/value", 3, 2, 2, "d"},
        {"observables/pressure_tensor/value", 3, 2, 2, "k_n"},
        {"observables/shear_stress/value", 1, 0, 0, "k_n"},
        {"observables/pressure/value", 1, 0, 0, "k_n"},
        {"observables/n1/value", 1, 0, 0, "k_n"},
        {"observables/lees_edwards_offset/value", 1, 0, 0, "d"},
        {"observables/strain/value", 1, 0, 0, NULL},
        {"observables/shear_rate/value", 1, 0, 0, "tau-1"},
        {"observables/energy/kinetic/value", 1, 0, 0, "k_n d+2"},
        {"observables/energy/rotational/value", 1, 0, 0, "k_n d+2"},
        {"observables/energy/elastic/value", 1, 0, 0, "k_n d+2"},
        {"observables/energy/total/value", 1, 0, 0, "k_n d+2"},
        {"observables/energy/power/value", 1, 0, 0, "k_n d+2 tau-1"},
        {"observables/energy/dissipation_drag/value", 1, 0, 0, "k_n d+2 tau-1"},
        {"observables/contacts/count/value", 1, 0, 0, NULL},
        {"observables/contacts/coordination/value", 1, 0, 0, NULL},
        {"observables/contacts/sliding_fraction/value", 1, 0, 0, NULL},
        {"observables/strain/step", 1, 0, 0, NULL},
        {"observables/strain/time", 1, 0, 0, "tau"},
        {"particles/all/position/step", 1, 0, 0, NULL},
        {"particles/all/position/time", 1, 0, 0, "tau"},
        {"particles/all/box/edges/step", 1, 0, 0, NULL},
        {"observables/contacts/count/time", 1, 0, 0, "tau"},
    };
    int all = 1;
    for (size_t i = 0; i < sizeof shapes / sizeof *shapes; i++) {
        hsize_t d[3] = {0, 0, 0};
        int rank = dims_of(f, shapes[i].path, d);
        int ok = rank == shapes[i].rank && d[0] == (hsize_t)T &&
                 (rank < 2 || d[1] == shapes[i].d1) && (rank < 3 || d[2] == shapes[i].d2);
        char unit[64] = "";
        int hu = attr_str(f, shapes[i].path, "unit", unit, sizeof unit) == 0;
        ok = ok && (shapes[i].unit ? hu && strcmp(unit, shapes[i].unit) == 0 : !hu);
        if (!ok) {
            all = 0;
            printf("     %s: rank %d dims %llu %llu %llu unit '%s'\n", shapes[i].path, rank,
                   (unsigned long long)d[0], (unsigned long long)d[1], (unsigned long long)d[2],
                   unit);
        }
    }
    CHECK(all, "%zu time-dependent datasets: shapes [T=%ld][...] and unit attributes right",
          sizeof shapes / sizeof *shapes, T);
    layout_box_species(f, T);
    hsize_t d[3];
    CHECK(dims_of(f, "particles/all/radius", d) == 1 && d[0] == N &&
              dims_of(f, "particles/all/mass", d) == 1 && d[0] == N,
          "particles/all/radius and mass are [N]");

    /* extensible, chunked, compressed */
    {
        hid_t ds = H5Dopen2(f, "particles/all/position/value", H5P_DEFAULT);
        hid_t sp = H5Dget_space(ds), pl = H5Dget_create_plist(ds);
        hsize_t cur[3], maxd[3], chunk[3];
        H5Sget_simple_extent_dims(sp, cur, maxd);
        int deflate = 0;
        for (int i = 0; i < H5Pget_nfilters(pl); i++) {
            unsigned flags;
            size_t nelem = 0;
            if (H5Pget_filter2(pl, (unsigned)i, &flags, &nelem, NULL, 0, NULL, NULL) ==
                H5Z_FILTER_DEFLATE)
                deflate = 1;
        }
        int ch = H5Pget_layout(pl) == H5D_CHUNKED && H5Pget_chunk(pl, 3, chunk) == 3 &&
                 chunk[0] == 1 && chunk[1] == N && chunk[2] == 2;
        CHECK(maxd[0] == H5S_UNLIMITED && ch && deflate,
              "position/value: unlimited first dimension, one frame per chunk, deflated");
        H5Pclose(pl), H5Sclose(sp), H5Dclose(ds);
        ds = H5Dopen2(f, "observables/shear_stress/value", H5P_DEFAULT);
        sp = H5Dget_space(ds), pl = H5Dget_create_plist(ds);
        H5Sget_simple_extent_dims(sp, cur, maxd);
        CHECK(maxd[0] == H5S_UNLIMITED && H5Pget_layout(pl) == H5D_CHUNKED,
              "shear_stress/value: unlimited, chunked");
        H5Pclose(pl), H5Sclose(sp), H5Dclose(ds);
    }

    /* parameters */
    int pok = 1;
    for (const rh_param_desc *pd = rh_params_table(); pd->name; pd++) {
        char p[96];
        snprintf(p, sizeof p, "parameters/%s", pd->name);
        hsize_t dd[1];
        char unit[64];
        if (dims_of(f, p, dd) != 0) pok = 0;
        if (pd->unit && *pd->unit &&
            (attr_str(f, p, "unit", unit, sizeof unit) != 0 || strcmp(unit, pd->unit) != 0))
            pok = 0;
    }
    double phi = 0;
    long seed = 0;
    read_all(f, "parameters/phi", H5T_NATIVE_DOUBLE, &phi);
    read_all(f, "parameters/seed", H5T_NATIVE_LONG, &seed);
    CHECK(pok && seed == 11,
          "every parameter of the table stored by name with its unit (seed "
          "%ld, phi %.17g)",
          seed, phi);

    /* the command log */
    hsize_t ll[1] = {0};
    dims_of(f, "rheod/command_log", ll);
    char *text = calloc(ll[0] + 1, 1);
    read_all(f, "rheod/command_log", H5T_NATIVE_CHAR, text);
    const char *want = "set-rate 1e-3\nrecord start layout.h5 every=5 what=all\nstatus\n";
    long steps[3] = {-1, -1, -1};
    hsize_t ls[1] = {0};
    dims_of(f, "rheod/command_step", ls);
    if (ls[0] == 3) read_all(f, "rheod/command_step", H5T_NATIVE_LONG, steps);
    CHECK(strcmp(text, want) == 0 && ls[0] == 3 && steps[0] == 0 && steps[2] == 101,
          "command log stored with the step of each line (%ld %ld %ld)", steps[0], steps[1],
          steps[2]);
    free(text);

    /* values against a rerun */
    ref rf;
    rerun(&rf, T);
    const char *bad = compare(f, &rf, T, 1);
    CHECK(!bad, "all %ld samples equal a rerun bit for bit (positions by tag)%s%s", T,
          bad ? ": " : "", bad ? bad : "");
    ref_free(&rf);
    H5Fclose(f);

    if (have_tool("h5dump")) {
        char cmd[1400], out[700];
        snprintf(out, sizeof out, "%s/layout.txt", dir);
        snprintf(cmd, sizeof cmd, "h5dump -H '%s' > '%s' 2>&1", path, out);
        int hr = system(cmd);
        FILE *fp = fopen(out, "r");
        char *dump = calloc(1 << 20, 1);
        size_t got = fp ? fread(dump, 1, (1 << 20) - 1, fp) : 0;
        if (fp) fclose(fp);
        (void)got;
        CHECK(hr == 0 && strstr(dump, "GROUP \"h5md\"") && strstr(dump, "GROUP \"particles\"") &&
                  strstr(dump, "DATASET \"value\"") && strstr(dump, "H5S_UNLIMITED"),
              "h5dump -H reads the recording (%zu bytes of header dump)", strlen(dump));
        free(dump);
    } else {
        printf("skip h5dump -H: h5dump is not installed\n");
    }

    /* refusals */
    rh_h5md_opts bad_o = o;
    bad_o.every = 0;
    char p2[600];
    snprintf(p2, sizeof p2, "%s/never.h5", dir);
    CHECK(rh_h5md_open(&r2, p2, s, &bad_o, why, sizeof why) == RH_ERANGE && access(p2, F_OK) != 0,
          "every=0 refused, no file: %s", why);
    rh_sim_free(s);
    rh_params pp;
    rh_params_default(&pp);
    pp.n = 50;
    rh_sim_new(&s, &pp, why, sizeof why);
    CHECK(rh_h5md_open(&r2, p2, s, &o, why, sizeof why) == RH_ESTATE, "no prepared sample: %s",
          why);
    rh_sim_free(s);

    /* batches: by count, by wall time, on flush */
    s = make();
    rh_h5md_opts fo;
    rh_h5md_opts_default(&fo);
    fo.every = 1;
    fo.flush_every = 10;
    fo.flush_seconds = 1e9;
    snprintf(p2, sizeof p2, "%s/count.h5", dir);
    rc = rh_h5md_open(&r2, p2, s, &fo, why, sizeof why);
    long w9 = -1, w10 = -1;
    for (int i = 1; rc == 0 && i <= 10; i++) {
        rh_sim_step(s);
        rh_h5md_append(r2, s);
        if (i == 9) w9 = rh_h5md_written(r2);
        if (i == 10) w10 = rh_h5md_written(r2);
    }
    CHECK(rc == 0 && w9 == 0 && w10 == 10, "flush_every=10: nothing written after 9 samples, "
                                           "10 after the 10th");
    rh_h5md_close(r2, why, sizeof why);
    fo.flush_every = 0;
    /* 1 s: three steps of this small sample take milliseconds even under ASan on a loaded
     * machine (0.05 s did not: a batch went out before the wait) */
    fo.flush_seconds = 1.0;
    snprintf(p2, sizeof p2, "%s/time.h5", dir);
    rc = rh_h5md_open(&r2, p2, s, &fo, why, sizeof why);
    for (int i = 0; rc == 0 && i < 3; i++) {
        rh_sim_step(s);
        rh_h5md_append(r2, s);
    }
    long before = rc == 0 ? rh_h5md_written(r2) : -1;
    usleep(1100000);
    rh_sim_step(s);
    if (rc == 0) rh_h5md_append(r2, s);
    long after = rc == 0 ? rh_h5md_written(r2) : -1;
    rh_sim_step(s);
    if (rc == 0) rh_h5md_append(r2, s);
    long pend = rc == 0 ? rh_h5md_samples(r2) - rh_h5md_written(r2) : -1;
    int frc = rc == 0 ? rh_h5md_flush(r2) : -1;
    CHECK(rc == 0 && before == 0 && after == 4 && pend == 1 && frc == 0 && rh_h5md_written(r2) == 5,
          "flush_seconds=1: a batch once the time passed (%ld then %ld), rh_h5md_flush "
          "writes the rest",
          before, after);
    rh_h5md_close(r2, why, sizeof why);
    rh_sim_free(s);

    /* a new sample under a running recording stops it */
    s = make();
    snprintf(p2, sizeof p2, "%s/restart.h5", dir);
    rh_h5md_open(&r2, p2, s, &o, why, sizeof why);
    for (int i = 0; i < 20; i++) {
        rh_sim_step(s);
        rh_h5md_append(r2, s);
    }
    rh_sim_prepare(s, why, sizeof why);
    rh_sim_step(s);
    rc = rh_h5md_append(r2, s);
    CHECK(rc == RH_ESTATE && rh_h5md_append(r2, s) == RH_ESTATE,
          "a re-prepared sample (step went back) stops the recording, sticky: %s",
          rh_h5md_error(r2));
    rc = rh_h5md_close(r2, why, sizeof why);
    f = H5Fopen(p2, H5F_ACC_RDONLY, H5P_DEFAULT);
    hsize_t dd[1] = {0};
    dims_of(f, "observables/strain/step", dd);
    CHECK(rc == RH_ESTATE && f >= 0 && dd[0] == 4,
          "its file still closes cleanly with the 4 samples before");
    if (f >= 0) H5Fclose(f);
    rh_sim_free(s);
}

/* ---- crash ---- */

/* The child: records (SWMR or plain) until killed, reporting after every batch how many
 * samples are in the file.  Once hold_at samples are in the file it stops in pause(), so
 * that the kill comes between two batches for sure. */
static void child(const char *path, int swmr, int fd, long hold_at)
{
    rh_sim *s = make();
    rh_h5md_opts o;
    rh_h5md_opts_default(&o);
    o.what = RH_REC_ALL;
    o.every = EVERY;
    o.flush_every = 4;
    o.flush_seconds = 1e9;
    o.swmr = swmr;
    rh_h5md *r;
    char why[256];
    if (rh_h5md_open(&r, path, s, &o, why, sizeof why) < 0) {
        fprintf(stderr, "child: %s\n", why);
        _exit(2);
    }
    long reported = 0;
    for (long i = 0; i < 2000000; i++) {
        rh_sim_step(s);
        if (rh_h5md_append(r, s) < 0) _exit(3);
        long w = rh_h5md_written(r);
        if (w != reported) {
            reported = w;
            if (write(fd, &w, sizeof w) != sizeof w) _exit(4);
            if (w >= hold_at)
                for (;;)
                    pause();
        }
    }
    _exit(5);
}

typedef struct crash_result {
    long flushed;     /* last batch the child reported */
    long steps;       /* samples with a step in the file */
    int plain_open;   /* H5Fopen without SWMR worked */
    int swmr_open;    /* H5Fopen with H5F_ACC_SWMR_READ worked */
    int batch_intact; /* the samples up to the last reported batch equal the rerun */
    int steps_intact; /* every sample with a step is complete and equals the rerun */
    int inflight;     /* the kill hit a batch: values or steps beyond the last report */
    const char *bad;  /* first dataset that differs (or cannot be read) */
    int cleared;      /* after h5clear -s: plain open works, h5dump -H works (-1: not run) */
} crash_result;

/* The shortest (longest) first dimension over the value datasets and time. */
static long value_extent(hid_t f, int longest)
{
    const char *vals[] = {"particles/all/position/value",         "particles/all/velocity/value",
                          "particles/all/angular_velocity/value", "particles/all/box/edges/value",
                          "observables/shear_stress/value",       "observables/energy/total/value",
                          "observables/contacts/count/value",     "observables/strain/time"};
    long m = -1;
    for (size_t i = 0; i < sizeof vals / sizeof *vals; i++) {
        hsize_t d[3] = {0};
        if (dims_of(f, vals[i], d) < 1) return -1;
        if (m < 0 || (longest ? (long)d[0] > m : (long)d[0] < m)) m = (long)d[0];
    }
    return m;
}

static void crash_once(const char *path, int swmr, long target, int hold, int delay_us,
                       const ref *rf, crash_result *res)
{
    memset(res, 0, sizeof *res);
    res->cleared = -1;
    unlink(path);
    int fds[2];
    if (pipe(fds) != 0) return;
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        child(path, swmr, fds[1], hold ? target : 1L << 60);
    }
    close(fds[1]);
    long w = 0, last = 0;
    while (last < target && read(fds[0], &w, sizeof w) == sizeof w)
        last = w;
    if (delay_us > 0) usleep((useconds_t)delay_us);
    kill(pid, SIGKILL);
    int status;
    waitpid(pid, &status, 0);
    while (read(fds[0], &w, sizeof w) == sizeof w)
        last = w; /* reported before it died */
    close(fds[0]);
    res->flushed = last;

    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    res->plain_open = f >= 0;
    if (f < 0) {
        /* an SWMR reader retries a block whose checksum fails, 100 times with growing
         * sleeps by default: a damaged file would hang the test for minutes */
        hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
        H5Pset_metadata_read_attempts(fapl, 2);
        f = H5Fopen(path, H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl);
        H5Pclose(fapl);
        res->swmr_open = f >= 0;
    }
    if (f < 0) return;
    hsize_t d[1] = {0};
    dims_of(f, "observables/strain/step", d);
    res->steps = (long)d[0];
    long sv = value_extent(f, 0);
    res->inflight = res->steps > res->flushed || value_extent(f, 1) > res->steps;
    if (res->steps >= res->flushed && res->flushed <= rf->T) {
        res->bad = compare(f, rf, res->flushed, 1);
        res->batch_intact = !res->bad;
    }
    if (res->batch_intact && sv >= res->steps && res->steps <= rf->T) {
        res->bad = compare(f, rf, res->steps, 1);
        res->steps_intact = !res->bad;
    }
    H5Fclose(f);

    if (hold && !res->plain_open && have_tool("h5clear")) {
        char cmd[4000];
        snprintf(cmd, sizeof cmd, "h5clear -s '%s' >/dev/null 2>&1", path);
        int ok = system(cmd) == 0;
        f = ok ? H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT) : -1;
        ok = f >= 0;
        if (f >= 0) H5Fclose(f);
        if (ok && have_tool("h5dump")) {
            snprintf(cmd, sizeof cmd, "h5dump -H '%s' >/dev/null 2>&1", path);
            ok = system(cmd) == 0;
        }
        res->cleared = ok;
    }
}

static void crashes(int swmr, const ref *rf)
{
    const char *mode = swmr ? "SWMR" : "plain";
    char path[600];
    snprintf(path, sizeof path, "%s/crash-%s.h5", dir, mode);
    srand(12345 + swmr);

    /* the guarantee: killed between two batches (the child holds after one) */
    const int held = 6;
    int ok_all = 1, opened = 0, cleared = 0, clear_tried = 0;
    for (int k = 0; k < held; k++) {
        long target = 4 * (2 + rand() % 40);
        crash_result res;
        crash_once(path, swmr, target, 1, 0, rf, &res);
        int open_ok = swmr ? res.swmr_open : res.plain_open;
        int ok = open_ok && res.steps == res.flushed && res.steps_intact;
        if (!ok)
            printf("     held trial %d (%s): flushed %ld, in file %ld, open plain %d swmr %d, "
                   "differs %s\n",
                   k, mode, res.flushed, res.steps, res.plain_open, res.swmr_open,
                   res.bad ? res.bad : "-");
        ok_all &= ok;
        opened += open_ok;
        if (res.cleared >= 0) clear_tried++, cleared += res.cleared;
    }
    CHECK(ok_all,
          "[%s] %d SIGKILLs between batches: the file opens (%s, %d/%d) and holds exactly the "
          "samples of the last batch, equal to a rerun bit for bit",
          mode, held, swmr ? "H5F_ACC_SWMR_READ" : "plain H5Fopen", opened, held);
    if (swmr)
        CHECK(clear_tried == 0 || cleared == clear_tried,
              "[SWMR] after h5clear -s such a file opens plainly and h5dump reads it (%d/%d)",
              cleared, clear_tried);
    else
        CHECK(1, "[plain] no h5clear needed: a killed plain file opens with plain H5Fopen");

    /* kills at random moments, some inside a batch: measured, not part of the guarantee */
    const char *env = getenv("RHEOD_CRASH_TRIALS");
    const int trials = env && atoi(env) >= 0 ? atoi(env) : 12;
    int n_open = 0, n_batch = 0, n_steps = 0, n_inflight = 0, n_inflight_bad = 0;
    for (int k = 0; k < trials; k++) {
        long target = 4 * (2 + rand() % 40);
        int delay = rand() % 3000;
        crash_result res;
        crash_once(path, swmr, target, 0, delay, rf, &res);
        n_open += res.plain_open || res.swmr_open;
        n_batch += res.batch_intact;
        n_steps += res.steps_intact;
        n_inflight += res.inflight;
        if (!res.steps_intact) {
            n_inflight_bad++;
            printf("     random trial %d (%s): flushed %ld, in file %ld, open plain %d swmr "
                   "%d, up to the batch intact %d, differs %s\n",
                   k, mode, res.flushed, res.steps, res.plain_open, res.swmr_open, res.batch_intact,
                   res.bad ? res.bad : "-");
        }
    }
    printf("info [%s] %d SIGKILLs at random moments (%d inside a batch): opened %d, samples "
           "up to the last batch intact %d, every sample with a step intact %d\n",
           mode, trials, n_inflight, n_open, n_batch, n_steps);
}

/* A reference run, then the crashes of crashes(), without and with SWMR */
static void recovery(void)
{
    ref rf;
    rerun(&rf, 4 * 50);
    crashes(0, &rf);
    crashes(1, &rf);
    ref_free(&rf);
}

static const tu_case cases[] = {TU_CASE(layout), TU_CASE(author_fallback), TU_CASE(recovery), {0}};

int main(int argc, char **argv)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/rheod-h5md-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    int rc = tu_main(argc, argv, cases);
    char cmd[700];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) printf("could not remove %s\n", dir);
    return rc;
}
