/* The H5MD recorder (see h5md.h; the layout, dataset by dataset, is in docs/files.md).
 *
 * Every time series is an H5MD time-dependent element: a group with `value` (extensible in
 * its first dimension) and `step`/`time`.  All elements are sampled together, so one pair
 * of step/time datasets (in observables/strain) serves all of them through hard links.
 *
 * Samples are copied into per-element memory buffers by rh_h5md_append; a batch writes,
 * for every element, its pending samples with one hyperslab write, then step and time, so
 * that the length of `step` never exceeds that of any `value`: after a crash the samples
 * with a step are complete.  Each dataset is flushed (H5Dflush) after its write, which
 * fixes that order on disk too.  Between batches nothing is written at all.
 *
 * Chunks: particle data one frame per chunk (split along the particles beyond 32768 of
 * them), shuffled and deflated; a frame's chunk is written once and never rewritten.
 * Scalars 1024 samples per chunk, not compressed, so a partly filled chunk is rewritten in
 * place by the next batch (same size, same address). */
#define _GNU_SOURCE /* fallocate */
#include <fcntl.h>
#include <hdf5.h>

#include "h5md.h"

#include <errno.h>
#include <math.h>
#include <pwd.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "error.h"
#include "state.h"

#define SCALAR_CHUNK   1024
#define PARTICLE_CHUNK 32768              /* particles per chunk of a frame */
#define MAX_PENDING    ((size_t)64 << 20) /* bytes of samples held before a forced batch */
#define LOG_LINE_MAX   4096

/* ---- helpers shared with checkpoint.c ---- */

void rh_h5__quiet(void)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

static herr_t find_errno(unsigned n, const H5E_error2_t *e, void *data)
{
    (void)n;
    const char *p = e->desc ? strstr(e->desc, "errno = ") : NULL;
    int v;
    if (p && sscanf(p + 8, "%d", &v) == 1 && v > 0) {
        *(int *)data = v;
        return 1; /* the innermost one is enough */
    }
    return 0;
}

int rh_h5__errno(void)
{
    int v = 0;
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, find_errno, &v);
    return v;
}

hid_t rh_h5__fapl(H5F_libver_t low)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl < 0) return H5I_INVALID_HID;
    if (H5Pset_libver_bounds(fapl, low, H5F_LIBVER_LATEST) < 0 ||
        H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0 || H5Pset_file_locking(fapl, 1, 1) < 0) {
        H5Pclose(fapl);
        return H5I_INVALID_HID;
    }
    return fapl;
}

static hid_t str_type(size_t len)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    if (t < 0) return t;
    if (H5Tset_size(t, len + 1) < 0 || H5Tset_strpad(t, H5T_STR_NULLTERM) < 0) {
        H5Tclose(t);
        return H5I_INVALID_HID;
    }
    return t;
}

int rh_h5__attr_str(hid_t obj, const char *name, const char *value)
{
    hid_t t = str_type(strlen(value)), sp = H5Screate(H5S_SCALAR), a = H5I_INVALID_HID;
    int ok = t >= 0 && sp >= 0 &&
             (a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT)) >= 0 &&
             H5Awrite(a, t, value) >= 0;
    if (a >= 0 && H5Aclose(a) < 0) ok = 0;
    if (sp >= 0) H5Sclose(sp);
    if (t >= 0) H5Tclose(t);
    return ok ? 0 : RH_EIO;
}

static int attr_num(hid_t obj, const char *name, hid_t ftype, hid_t mtype, int n, const void *v)
{
    hsize_t dims[1] = {(hsize_t)n};
    hid_t sp = n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, NULL);
    hid_t a = H5I_INVALID_HID;
    int ok = sp >= 0 && (a = H5Acreate2(obj, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT)) >= 0 &&
             H5Awrite(a, mtype, v) >= 0;
    if (a >= 0 && H5Aclose(a) < 0) ok = 0;
    if (sp >= 0) H5Sclose(sp);
    return ok ? 0 : RH_EIO;
}

/* A string-array attribute. */
static int attr_strs(hid_t obj, const char *name, const char *const *v, int n)
{
    size_t w = 0;
    for (int i = 0; i < n; i++)
        if (strlen(v[i]) > w) w = strlen(v[i]);
    char *buf = calloc((size_t)n, w + 1);
    if (!buf) return RH_ENOMEM;
    for (int i = 0; i < n; i++)
        memcpy(buf + (size_t)i * (w + 1), v[i], strlen(v[i]));
    hsize_t dims[1] = {(hsize_t)n};
    hid_t t = str_type(w), sp = H5Screate_simple(1, dims, NULL), a = H5I_INVALID_HID;
    int ok = t >= 0 && sp >= 0 &&
             (a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT)) >= 0 &&
             H5Awrite(a, t, buf) >= 0;
    if (a >= 0 && H5Aclose(a) < 0) ok = 0;
    if (sp >= 0) H5Sclose(sp);
    if (t >= 0) H5Tclose(t);
    free(buf);
    return ok ? 0 : RH_EIO;
}

/* A parameter's unit: the table's, but for the dashpots, whose coefficient is a force per
 * velocity (k_n tau) with dashpot=plain and a rate (tau-1) with dashpot=reduced, where it
 * is multiplied by the reduced mass. */
static const char *param_unit(const rh_param_desc *d, const rh_params *p)
{
    if ((strcmp(d->name, "gn") == 0 || strcmp(d->name, "gt") == 0) &&
        p->dashpot == RH_DASHPOT_REDUCED)
        return "tau-1";
    return d->unit;
}

int rh_h5__param_write(hid_t g, const rh_param_desc *d, const rh_params *p)
{
    const char *base = (const char *)p + d->offset;
    hid_t sp = H5Screate(H5S_SCALAR), ds = H5I_INVALID_HID, t = H5I_INVALID_HID;
    int ok = sp >= 0;
    if (ok && d->type == 'e') {
        const char *name = d->names[*(const int *)base];
        ok = (t = str_type(strlen(name))) >= 0 &&
             (ds = H5Dcreate2(g, d->name, t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)) >= 0 &&
             H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, name) >= 0;
        if (ok) {
            char list[128] = "";
            for (int i = 0; d->names[i]; i++) {
                strncat(list, i ? "|" : "", sizeof list - strlen(list) - 1);
                strncat(list, d->names[i], sizeof list - strlen(list) - 1);
            }
            ok = rh_h5__attr_str(ds, "values", list) == 0;
        }
    } else if (ok) {
        int l = d->type == 'l';
        ok = (ds = H5Dcreate2(g, d->name, l ? H5T_STD_I64LE : H5T_IEEE_F64LE, sp, H5P_DEFAULT,
                              H5P_DEFAULT, H5P_DEFAULT)) >= 0 &&
             H5Dwrite(ds, l ? H5T_NATIVE_LONG : H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                      base) >= 0;
    }
    const char *unit = param_unit(d, p);
    if (ok && unit && *unit) ok = rh_h5__attr_str(ds, "unit", unit) == 0;
    if (ok && d->help) ok = rh_h5__attr_str(ds, "help", d->help) == 0;
    if (ds >= 0 && H5Dclose(ds) < 0) ok = 0;
    if (t >= 0) H5Tclose(t);
    if (sp >= 0) H5Sclose(sp);
    return ok ? 0 : RH_EIO;
}

/* ---- the recorder ---- */

enum src {
    SRC_OBS_D,  /* a double of rh_obs at `off` */
    SRC_OBS_L,  /* a long of rh_obs at `off` */
    SRC_TENSOR, /* the pressure tensor [[pxx, pxy], [pyx, pyy]] */
    SRC_EDGES,  /* the box vectors as rows: [[L, 0], [offset, L]] */
    SRC_POS,    /* [N][2] by tag */
    SRC_IMAGE,  /* [N][2] by tag: periodic image counts (int64 in memory) */
    SRC_VEL,    /* [N][2] by tag */
    SRC_OMEGA,  /* [N] by tag */
};

typedef struct elem {
    const char *path; /* below the file root */
    const char *unit; /* NULL: dimensionless, no attribute */
    const char *desc; /* a `description` attribute, or NULL */
    int src;
    size_t off;
    int rank;           /* of one sample */
    hsize_t shape[2];   /* of one sample */
    size_t per;         /* values per sample */
    hid_t value;        /* dataset */
    unsigned char *buf; /* pending samples */
    size_t cap;         /* bytes */
} elem;

#define MAX_ELEMS 32

struct rh_h5md {
    char path[4096];
    hid_t file;
    hid_t step, time;   /* the shared step/time datasets */
    hid_t log, logstep; /* rheod/command_log text and the step of each line */
    int swmr;
    long n, every, flush_every;
    double flush_seconds;
    long samples, written; /* kept, of those in the file */
    long pending;          /* kept, not yet written */
    long last_step;        /* step of the last sample, -1 before the first */
    long cur_step;         /* step of the last append (for the log) */
    double last_flush;     /* monotonic seconds */
    elem el[MAX_ELEMS];
    int nel;
    int64_t *pstep;
    double *ptime;
    size_t pcap, tcap; /* samples of pstep, ptime */
    char *logbuf;
    size_t loglen, logcap;
    int64_t *logsteps;
    size_t nlog, logscap;
    long logwritten; /* bytes of text in the file */
    long loglines;   /* lines in the file */
    double *frame;   /* N doubles * 2 scratch for sorting by tag */
    /* periodic images (with positions): each particle's unwrapped position at the last
     * sample, by tag ([N][2]), and the box and strain it was taken at */
    double *unwrapped;
    double prev_L, prev_strain;
    int have_prev;
    int rc;
    int io_failed;     /* a write failed: the file is not touched again */
    int fd;            /* the file's descriptor (HDF5's), -1 where nothing can be reserved */
    off_t reserved_to; /* disk allocated up to here (may lie beyond the file's end) */
    char err[256];
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int set_err(rh_h5md *r, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int set_err(rh_h5md *r, int code, const char *fmt, ...)
{
    if (r->rc < 0) return r->rc;
    r->rc = code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->err, sizeof r->err, fmt, ap);
    va_end(ap);
    return code;
}

void rh_h5md_opts_default(rh_h5md_opts *o)
{
    memset(o, 0, sizeof *o);
    o->what = RH_REC_STRESS | RH_REC_ENERGY;
    o->every = 100;
    o->flush_every = 0;
    o->flush_seconds = 1.0;
    o->deflate = 2;
    o->overwrite = 0;
    o->swmr = 1;
    o->author = NULL;
}

/* The words of what= (the wire's and the file's "recorded"), one per RH_REC_* bit, then "all". */
static const struct {
    const char *name;
    unsigned bit;
} words[] = {{"stress", RH_REC_STRESS},       {"energy", RH_REC_ENERGY},
             {"positions", RH_REC_POSITIONS}, {"velocities", RH_REC_VELOCITIES},
             {"contacts", RH_REC_CONTACTS},   {"all", RH_REC_ALL}};

const char *rh_h5md_what_names(unsigned what, char *buf, size_t len)
{
    buf[0] = '\0';
    for (size_t i = 0; i < sizeof words / sizeof *words; i++)
        if (words[i].bit != RH_REC_ALL && (what & words[i].bit)) {
            if (buf[0]) strncat(buf, ",", len - strlen(buf) - 1);
            strncat(buf, words[i].name, len - strlen(buf) - 1);
        }
    return buf;
}

int rh_h5md_parse_what(const char *list, unsigned *what, char *why, size_t whylen)
{
    unsigned bits = 0;
    const char *p = list;
    if (!p || !*p) {
        snprintf(why, whylen, "what= needs a list: stress,energy,positions,velocities,contacts");
        return RH_EINVAL;
    }
    while (*p) {
        const char *e = strchr(p, ',');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        size_t i;
        for (i = 0; i < sizeof words / sizeof *words; i++)
            if (strlen(words[i].name) == len && strncmp(words[i].name, p, len) == 0) break;
        if (i == sizeof words / sizeof *words) {
            snprintf(why, whylen,
                     "what=: unknown '%.*s' (stress, energy, positions, velocities, contacts, "
                     "all)",
                     (int)(len > 32 ? 32 : len), p);
            return RH_EINVAL;
        }
        bits |= words[i].bit;
        p += len;
        if (*p == ',') {
            p++;
            if (!*p) {
                snprintf(why, whylen, "what=: list ends with ','");
                return RH_EINVAL;
            }
        }
    }
    *what = bits;
    return 0;
}

static void add(rh_h5md *r, const char *path, const char *unit, const char *desc, int src,
                size_t off)
{
    elem *e = &r->el[r->nel++];
    memset(e, 0, sizeof *e);
    e->path = path, e->unit = unit, e->desc = desc, e->src = src, e->off = off;
    e->value = H5I_INVALID_HID;
    switch (src) {
    case SRC_TENSOR:
        e->rank = 2, e->shape[0] = 2, e->shape[1] = 2;
        break;
    case SRC_EDGES:
        e->rank = 2, e->shape[0] = 2, e->shape[1] = 2;
        break;
    case SRC_POS:
    case SRC_IMAGE:
    case SRC_VEL:
        e->rank = 2, e->shape[0] = (hsize_t)r->n, e->shape[1] = 2;
        break;
    case SRC_OMEGA:
        e->rank = 1, e->shape[0] = (hsize_t)r->n;
        break;
    default:
        e->rank = 0;
    }
    e->per = 1;
    for (int k = 0; k < e->rank; k++)
        e->per *= (size_t)e->shape[k];
}

#define OBS(f) offsetof(rh_obs, f)

/* The elements a recording holds, in file order. */
static void plan(rh_h5md *r, unsigned what)
{
    r->nel = 0;
    add(r, "observables/strain", NULL, "accumulated shear strain", SRC_OBS_D, OBS(strain));
    add(r, "observables/shear_rate", "tau-1", "imposed shear rate gdot", SRC_OBS_D, OBS(gdot));
    add(r, "observables/lees_edwards_offset", "d",
        "x shift of the periodic image above the box (Lees-Edwards), in [0, L)", SRC_OBS_D,
        OBS(offset));
    add(r, "particles/all/box/edges", "d",
        "the box vectors as rows, [[L, 0], [offset, L]]: the image above is shifted by "
        "lees_edwards_offset (LAMMPS's tilt xy)",
        SRC_EDGES, 0);
    if (what & RH_REC_STRESS) {
        add(r, "observables/shear_stress", "k_n", "sigma_xy = -P_xy", SRC_OBS_D, OBS(sxy));
        add(r, "observables/pressure", "k_n", "p = (P_xx + P_yy)/2", SRC_OBS_D, OBS(p));
        add(r, "observables/n1", "k_n", "first normal stress difference -(P_xx - P_yy)", SRC_OBS_D,
            OBS(n1));
        add(r, "observables/pressure_tensor", "k_n",
            "[[P_xx, P_xy], [P_yx, P_yy]], kinetic + contact virial (not symmetrised)", SRC_TENSOR,
            0);
    }
    if (what & RH_REC_ENERGY) {
        add(r, "observables/energy/kinetic", "k_n d+2",
            "translational, relative to the affine flow", SRC_OBS_D, OBS(ekin));
        add(r, "observables/energy/rotational", "k_n d+2", NULL, SRC_OBS_D, OBS(erot));
        add(r, "observables/energy/elastic", "k_n d+2", "normal + tangential springs", SRC_OBS_D,
            OBS(eel));
        add(r, "observables/energy/total", "k_n d+2", NULL, SRC_OBS_D, OBS(etot));
        add(r, "observables/energy/power", "k_n d+2 tau-1", "work rate of the driving", SRC_OBS_D,
            OBS(power));
        add(r, "observables/energy/dissipation_drag", "k_n d+2 tau-1", NULL, SRC_OBS_D,
            OBS(diss_drag));
        add(r, "observables/energy/dissipation_dashpot", "k_n d+2 tau-1", NULL, SRC_OBS_D,
            OBS(diss_dashpot));
        add(r, "observables/energy/dissipation_friction", "k_n d+2 tau-1", "Coulomb slip",
            SRC_OBS_D, OBS(diss_fric));
        add(r, "observables/energy/velocity_fluctuation", "d+2 tau-2",
            "<|u|^2>, u the velocity relative to the affine flow", SRC_OBS_D, OBS(dv2));
    }
    if (what & RH_REC_CONTACTS) {
        add(r, "observables/contacts/count", NULL, "closed contacts", SRC_OBS_L, OBS(ncontact));
        add(r, "observables/contacts/sliding", NULL, "contacts at the Coulomb limit", SRC_OBS_L,
            OBS(nslide));
        add(r, "observables/contacts/coordination", NULL, "Z = 2 contacts / N", SRC_OBS_D, OBS(z));
        add(r, "observables/contacts/sliding_fraction", NULL, "sliding / contacts", SRC_OBS_D,
            OBS(frac_slide));
        add(r, "observables/contacts/max_overlap", NULL,
            "largest overlap / smaller radius of its pair", SRC_OBS_D, OBS(max_overlap));
    }
    if (what & RH_REC_POSITIONS) {
        add(r, "particles/all/position", "d", "wrapped into the box [0, L)^2, index = tag", SRC_POS,
            0);
        add(r, "particles/all/image", NULL,
            "periodic image (ix, iy): unwrapped position = position + ix edges[0] + iy edges[1]",
            SRC_IMAGE, 0);
    }
    if (what & RH_REC_VELOCITIES) {
        add(r, "particles/all/velocity", "d tau-1", "lab frame (includes the affine flow)", SRC_VEL,
            0);
        add(r, "particles/all/angular_velocity", "tau-1", NULL, SRC_OMEGA, 0);
    }
}
#undef OBS

/* ---- file creation ---- */

static hid_t lcpl_intermediate(void)
{
    hid_t l = H5Pcreate(H5P_LINK_CREATE);
    if (l >= 0 && H5Pset_create_intermediate_group(l, 1) < 0) {
        H5Pclose(l);
        return H5I_INVALID_HID;
    }
    return l;
}

static hid_t mk_group(hid_t parent, const char *name)
{
    hid_t l = lcpl_intermediate();
    hid_t g = l >= 0 ? H5Gcreate2(parent, name, l, H5P_DEFAULT, H5P_DEFAULT) : l;
    if (l >= 0) H5Pclose(l);
    return g;
}

/* An extensible series [0][shape...] in group g. */
static hid_t mk_series(hid_t g, const char *name, hid_t ftype, int rank, const hsize_t *shape,
                       int particle, int deflate)
{
    hsize_t dims[3] = {0}, maxd[3] = {H5S_UNLIMITED}, chunk[3] = {SCALAR_CHUNK};
    for (int k = 0; k < rank; k++)
        dims[k + 1] = maxd[k + 1] = chunk[k + 1] = shape[k];
    if (particle) {
        chunk[0] = 1;
        if (chunk[1] > PARTICLE_CHUNK) chunk[1] = PARTICLE_CHUNK;
    } else if (rank > 0) {
        chunk[0] = SCALAR_CHUNK / 4; /* small vectors and tensors */
    }
    hid_t sp = H5Screate_simple(rank + 1, dims, maxd);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    hid_t d = H5I_INVALID_HID;
    int ok = sp >= 0 && dcpl >= 0 && H5Pset_chunk(dcpl, rank + 1, chunk) >= 0;
    if (ok && particle && deflate > 0)
        ok = H5Pset_shuffle(dcpl) >= 0 && H5Pset_deflate(dcpl, (unsigned)deflate) >= 0;
    if (ok) d = H5Dcreate2(g, name, ftype, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (dcpl >= 0) H5Pclose(dcpl);
    if (sp >= 0) H5Sclose(sp);
    return d;
}

/* A time-independent [N] dataset in tag order. */
static int write_static(hid_t g, const char *name, const double *by_tag, long n, const char *unit)
{
    hsize_t dims[1] = {(hsize_t)n};
    hid_t sp = H5Screate_simple(1, dims, NULL), d = H5I_INVALID_HID;
    int ok =
        sp >= 0 &&
        (d = H5Dcreate2(g, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)) >= 0 &&
        H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, by_tag) >= 0 &&
        (!unit || rh_h5__attr_str(d, "unit", unit) == 0);
    if (d >= 0 && H5Dclose(d) < 0) ok = 0;
    if (sp >= 0) H5Sclose(sp);
    return ok ? 0 : RH_EIO;
}

/* particles/all/species [N] i32 by tag: 0 for the small disks, 1 for the large, split at
 * the middle of the smallest and the largest radius (all 0 when all radii are equal). */
static int write_species(hid_t g, const rh_view *v)
{
    double lo = INFINITY, hi = -INFINITY;
    for (long i = 0; i < v->n; i++) {
        if (v->rad[i] < lo) lo = v->rad[i];
        if (v->rad[i] > hi) hi = v->rad[i];
    }
    int32_t *sp_by_tag = malloc((size_t)v->n * sizeof *sp_by_tag);
    if (!sp_by_tag) return RH_ENOMEM;
    for (long i = 0; i < v->n; i++)
        sp_by_tag[v->tag[i]] = hi > lo && v->rad[i] > 0.5 * (lo + hi);
    hsize_t dims[1] = {(hsize_t)v->n};
    hid_t sp = H5Screate_simple(1, dims, NULL), d = H5I_INVALID_HID;
    char desc[160];
    snprintf(desc, sizeof desc, "0: small disks (radius %.17g d), 1: large (radius %.17g d)", lo,
             hi);
    int ok = sp >= 0 &&
             (d = H5Dcreate2(g, "species", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT,
                             H5P_DEFAULT)) >= 0 &&
             H5Dwrite(d, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, sp_by_tag) >= 0 &&
             rh_h5__attr_str(d, "description", desc) == 0;
    if (d >= 0 && H5Dclose(d) < 0) ok = 0;
    if (sp >= 0) H5Sclose(sp);
    free(sp_by_tag);
    return ok ? 0 : RH_EIO;
}

/* h5md/author/name: the name the caller gave, else $USER, else the login name of the
 * process's user, else "unknown" (as the daemon's --author default). */
static const char *author_name(const char *given, char *buf, size_t len)
{
    if (given && *given) return given;
    const char *user = getenv("USER");
    if (user && *user) return user;
    struct passwd pw, *res = NULL;
    char pwbuf[1024];
    if (getpwuid_r(getuid(), &pw, pwbuf, sizeof pwbuf, &res) == 0 && res && res->pw_name &&
        *res->pw_name) {
        snprintf(buf, len, "%s", res->pw_name);
        return buf;
    }
    return "unknown";
}

/* Everything up to the first sample.  Returns 0 or sets r->rc. */
static int build(rh_h5md *r, const rh_sim *s, const rh_h5md_opts *o, unsigned what)
{
    hid_t f = r->file, g = H5I_INVALID_HID;
    int ok = 1;
#define TRY(expr, what_)                                                                           \
    do {                                                                                           \
        if (ok && !(expr)) {                                                                       \
            ok = 0;                                                                                \
            set_err(r, RH_EIO, "cannot create %s in '%.200s'", what_, r->path);                    \
        }                                                                                          \
    } while (0)
#define CLOSE_G()                                                                                  \
    do {                                                                                           \
        if (g >= 0 && H5Gclose(g) < 0) ok = 0;                                                     \
        g = H5I_INVALID_HID;                                                                       \
    } while (0)

    /* h5md: version, author, creator, the units module */
    int version[2] = {1, 1}, uversion[2] = {1, 0}, dim = 2;
    TRY((g = mk_group(f, "h5md")) >= 0, "h5md");
    TRY(attr_num(g, "version", H5T_STD_I32LE, H5T_NATIVE_INT, 2, version) == 0, "h5md");
    CLOSE_G();
    char login[256];
    TRY((g = mk_group(f, "h5md/author")) >= 0, "h5md/author");
    TRY(rh_h5__attr_str(g, "name", author_name(o->author, login, sizeof login)) == 0,
        "h5md/author");
    CLOSE_G();
    TRY((g = mk_group(f, "h5md/creator")) >= 0, "h5md/creator");
    TRY(rh_h5__attr_str(g, "name", "rheod") == 0, "h5md/creator");
    TRY(rh_h5__attr_str(g, "version", RHEOD_VERSION) == 0, "h5md/creator");
    CLOSE_G();
    TRY((g = mk_group(f, "h5md/modules/units")) >= 0, "h5md/modules/units");
    TRY(attr_num(g, "version", H5T_STD_I32LE, H5T_NATIVE_INT, 2, uversion) == 0, "units");
    TRY(rh_h5__attr_str(g, "system",
                        "rheod reduced units: length d (the small diameter), mass rho d+2, "
                        "stiffness k_n; time tau = sqrt(rho d+2 / k_n)") == 0,
        "units");
    CLOSE_G();

    /* particles/all: box, radius, mass */
    static const char *const periodic[2] = {"periodic", "periodic"};
    TRY((g = mk_group(f, "particles/all/box")) >= 0, "particles/all/box");
    TRY(attr_num(g, "dimension", H5T_STD_I32LE, H5T_NATIVE_INT, 0, &dim) == 0, "box");
    TRY(attr_strs(g, "boundary", periodic, 2) == 0, "box");
    TRY(rh_h5__attr_str(g, "lees_edwards",
                        "sheared in x along y (Lees-Edwards): the image above is shifted by "
                        "observables/lees_edwards_offset, in [0, L), which moves with "
                        "shear_rate * L; edges holds it as the tilt: rows (L, 0), (offset, L)") ==
            0,
        "box");
    CLOSE_G();
    rh_view v;
    rh_sim_view(s, &v);
    double *by_tag = r->frame;
    for (long i = 0; i < v.n; i++)
        by_tag[v.tag[i]] = v.rad[i];
    TRY((g = H5Gopen2(f, "particles/all", H5P_DEFAULT)) >= 0, "particles/all");
    TRY(write_static(g, "radius", by_tag, v.n, "d") == 0, "particles/all/radius");
    for (long i = 0; i < v.n; i++)
        by_tag[v.tag[i]] = s->mass[i];
    TRY(write_static(g, "mass", by_tag, v.n, "rho d+2") == 0, "particles/all/mass");
    TRY(write_species(g, &v) == 0, "particles/all/species");
    CLOSE_G();

    /* the elements; the first one owns step and time */
    for (int k = 0; k < r->nel && ok; k++) {
        elem *e = &r->el[k];
        TRY((g = mk_group(f, e->path)) >= 0, e->path);
        int particle =
            e->src == SRC_POS || e->src == SRC_IMAGE || e->src == SRC_VEL || e->src == SRC_OMEGA;
        hid_t ft = e->src == SRC_OBS_L   ? H5T_STD_I64LE
                   : e->src == SRC_IMAGE ? H5T_STD_I32LE
                                         : H5T_IEEE_F64LE;
        TRY((e->value = mk_series(g, "value", ft, e->rank, e->shape, particle, o->deflate)) >= 0,
            e->path);
        if (e->unit) TRY(rh_h5__attr_str(e->value, "unit", e->unit) == 0, e->path);
        if (e->desc) TRY(rh_h5__attr_str(g, "description", e->desc) == 0, e->path);
        if (k == 0) {
            TRY((r->step = mk_series(g, "step", H5T_STD_I64LE, 0, NULL, 0, 0)) >= 0, "step");
            TRY((r->time = mk_series(g, "time", H5T_IEEE_F64LE, 0, NULL, 0, 0)) >= 0, "time");
            TRY(rh_h5__attr_str(r->time, "unit", "tau") == 0, "time");
        } else {
            char src[160];
            snprintf(src, sizeof src, "/%s/step", r->el[0].path);
            TRY(H5Lcreate_hard(f, src, g, "step", H5P_DEFAULT, H5P_DEFAULT) >= 0, e->path);
            snprintf(src, sizeof src, "/%s/time", r->el[0].path);
            TRY(H5Lcreate_hard(f, src, g, "time", H5P_DEFAULT, H5P_DEFAULT) >= 0, e->path);
        }
        CLOSE_G();
    }

    /* parameters, and rheod's own group */
    TRY((g = mk_group(f, "parameters")) >= 0, "parameters");
    for (const rh_param_desc *d = rh_params_table(); d->name && ok; d++)
        TRY(rh_h5__param_write(g, d, rh_sim_params(s)) == 0, d->name);
    CLOSE_G();
    char wbuf[96];
    long every = r->every;
    TRY((g = mk_group(f, "rheod")) >= 0, "rheod");
    TRY(rh_h5__attr_str(g, "software_version", RHEOD_VERSION) == 0, "rheod");
    TRY(rh_h5__attr_str(g, "recorded", rh_h5md_what_names(what, wbuf, sizeof wbuf)) == 0, "rheod");
    TRY(attr_num(g, "every", H5T_STD_I64LE, H5T_NATIVE_LONG, 0, &every) == 0, "rheod");
    TRY(rh_h5__attr_str(g, "particle_order",
                        "per-particle data is indexed by the particle's tag (its identity)") == 0,
        "rheod");
    TRY((r->log = mk_series(g, "command_log", H5T_NATIVE_CHAR, 0, NULL, 0, 0)) >= 0,
        "rheod/command_log");
    TRY(rh_h5__attr_str(r->log, "description",
                        "the session's commands, one per line, each ended by LF") == 0,
        "rheod/command_log");
    TRY((r->logstep = mk_series(g, "command_step", H5T_STD_I64LE, 0, NULL, 0, 0)) >= 0,
        "rheod/command_step");
    TRY(rh_h5__attr_str(r->logstep, "description",
                        "for line k of command_log: the step the sample was at") == 0,
        "rheod/command_step");
    CLOSE_G();
#undef TRY
#undef CLOSE_G
    if (!ok) set_err(r, RH_EIO, "cannot create the layout of '%.200s'", r->path);
    return ok ? 0 : r->rc;
}

static void free_rec(rh_h5md *r)
{
    for (int k = 0; k < r->nel; k++)
        free(r->el[k].buf);
    free(r->pstep);
    free(r->ptime);
    free(r->logbuf);
    free(r->logsteps);
    free(r->frame);
    free(r->unwrapped);
    free(r);
}

static void close_ids(rh_h5md *r)
{
    for (int k = 0; k < r->nel; k++)
        if (r->el[k].value >= 0) {
            if (H5Dclose(r->el[k].value) < 0) set_err(r, RH_EIO, "closing a dataset failed");
            r->el[k].value = H5I_INVALID_HID;
        }
    hid_t *ids[] = {&r->step, &r->time, &r->log, &r->logstep};
    for (size_t i = 0; i < sizeof ids / sizeof *ids; i++)
        if (*ids[i] >= 0) {
            if (H5Dclose(*ids[i]) < 0) set_err(r, RH_EIO, "closing a dataset failed");
            *ids[i] = H5I_INVALID_HID;
        }
}

/* Disk space for what comes next, allocated before HDF5 writes it.  HDF5 1.10 does not
 * survive a failed write (isolate.h): after one the file can neither be closed nor left
 * open at exit.  So before a batch the space it needs (twice its raw bytes, and a margin
 * for the metadata and the close) is allocated beyond the file's end (fallocate, keeping
 * the size); when the disk (or the quota, or the file size limit) cannot give it, the
 * recording stops there, cleanly, with the system's word for it, and the close writes into
 * space already held.  Where the file system cannot allocate ahead (EOPNOTSUPP) nothing is
 * reserved.  Returns 0, or the errno. */
#define RESERVE_MARGIN ((off_t)256 << 10)
static int reserve(rh_h5md *r, size_t bytes)
{
    if (r->fd < 0) return 0;
    struct stat st;
    if (fstat(r->fd, &st) != 0) return 0;
    const off_t need = (off_t)bytes * 2 + RESERVE_MARGIN;
    if (st.st_size + need <= r->reserved_to) return 0;
    /* an allocation that keeps the size passes the file size limit: check it here, or the
     * write that grows the file fails inside HDF5 (EFBIG) */
    struct rlimit fl;
    if (getrlimit(RLIMIT_FSIZE, &fl) == 0 && fl.rlim_cur != RLIM_INFINITY &&
        (rlim_t)(st.st_size + need) > fl.rlim_cur)
        return EFBIG;
    if (fallocate(r->fd, FALLOC_FL_KEEP_SIZE, st.st_size, need) != 0) {
        if (errno == EOPNOTSUPP || errno == ENOSYS) {
            r->fd = -1;
            return 0;
        }
        return errno ? errno : EIO;
    }
    r->reserved_to = st.st_size + need;
    return 0;
}

int rh_h5md_open(rh_h5md **out, const char *path, const rh_sim *s, const rh_h5md_opts *opts,
                 char *why, size_t whylen)
{
    rh_h5md_opts o;
    if (opts)
        o = *opts;
    else
        rh_h5md_opts_default(&o);
    if (!s || !rh_sim_prepared(s)) {
        snprintf(why, whylen, "no prepared sample to record");
        return RH_ESTATE;
    }
    if (o.every < 1) {
        snprintf(why, whylen, "every=%ld: must be at least 1", o.every);
        return RH_ERANGE;
    }
    if (o.flush_every < 0) {
        snprintf(why, whylen, "flush_every=%ld must not be negative", o.flush_every);
        return RH_ERANGE;
    }
    if (!(o.flush_seconds > 0 && isfinite(o.flush_seconds))) {
        snprintf(why, whylen, "flush_seconds must be positive");
        return RH_ERANGE;
    }
    if (o.deflate < 0 || o.deflate > 9) {
        snprintf(why, whylen, "deflate level %d outside 0..9", o.deflate);
        return RH_ERANGE;
    }
    if (o.what & ~(unsigned)RH_REC_ALL) {
        snprintf(why, whylen, "unknown bits in what");
        return RH_EINVAL;
    }
    unsigned what = o.what ? o.what : RH_REC_STRESS | RH_REC_ENERGY;
    if (strlen(path) >= sizeof((rh_h5md *)0)->path) {
        snprintf(why, whylen, "path too long");
        return RH_EINVAL;
    }
    struct stat st;
    if (!o.overwrite && lstat(path, &st) == 0) {
        snprintf(why, whylen,
                 "'%.200s' exists: choose another name (recordings never replace "
                 "a file)",
                 path);
        return RH_EIO;
    }
    if (lstat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
        snprintf(why, whylen, "'%.200s' is a directory", path);
        return RH_EIO;
    }

    rh_h5__quiet();
    rh_h5md *r = calloc(1, sizeof *r);
    if (!r) return RH_ENOMEM;
    snprintf(r->path, sizeof r->path, "%s", path);
    r->file = r->step = r->time = r->log = r->logstep = H5I_INVALID_HID;
    r->fd = -1;
    r->swmr = o.swmr != 0;
    r->n = rh_sim_params(s)->n;
    r->every = o.every;
    r->flush_every = o.flush_every;
    r->flush_seconds = o.flush_seconds;
    r->last_step = -1;
    r->cur_step = rh_sim_obs(s)->step;
    r->last_flush = now_s();
    r->frame = calloc((size_t)r->n * 2, sizeof(double));
    if (what & RH_REC_POSITIONS) r->unwrapped = calloc((size_t)r->n * 2, sizeof(double));
    if (!r->frame || (what & RH_REC_POSITIONS && !r->unwrapped)) {
        free_rec(r);
        return RH_ENOMEM;
    }
    plan(r, what);

    hid_t fapl = rh_h5__fapl(r->swmr ? H5F_LIBVER_LATEST : H5F_LIBVER_EARLIEST);
    r->file = fapl >= 0
                  ? H5Fcreate(path, o.overwrite ? H5F_ACC_TRUNC : H5F_ACC_EXCL, H5P_DEFAULT, fapl)
                  : H5I_INVALID_HID;
    int err = errno;
    if (fapl >= 0) H5Pclose(fapl);
    if (r->file < 0) {
        snprintf(why, whylen, "cannot create '%.200s' (%s)", path, strerror(err));
        free_rec(r);
        return RH_EIO;
    }
    void *handle = NULL;
    if (H5Fget_vfd_handle(r->file, H5P_DEFAULT, &handle) >= 0 && handle) r->fd = *(int *)handle;
    /* the layout, and a first frame of every element, before anything is written */
    size_t first = 0;
    for (int k = 0; k < r->nel; k++)
        first += r->el[k].per * 8;
    int rc = 0, e = reserve(r, first + (size_t)r->n * 16);
    if (e) rc = set_err(r, RH_EIO, "cannot create '%.200s': %s", path, strerror(e));
    if (rc == 0) rc = build(r, s, &o, what);
    if (rc == 0 && H5Fflush(r->file, H5F_SCOPE_LOCAL) < 0)
        rc = set_err(r, RH_EIO, "cannot write '%.200s'", path);
    if (rc == 0 && r->swmr && H5Fstart_swmr_write(r->file) < 0)
        rc = set_err(r, RH_EIO, "cannot switch '%.200s' to SWMR writing", path);
    if (rc < 0) {
        snprintf(why, whylen, "%s", r->err);
        close_ids(r);
        H5Fclose(r->file);
        remove(path);
        free_rec(r);
        return rc;
    }
    *out = r;
    return 0;
}

/* ---- samples ---- */

static int grow(void **p, size_t *cap, size_t need, size_t esize)
{
    if (need <= *cap) return 0;
    size_t c = *cap ? *cap : 64;
    while (c < need)
        c *= 2;
    void *q = realloc(*p, c * esize);
    if (!q) return RH_ENOMEM;
    *p = q;
    *cap = c;
    return 0;
}

static size_t pending_bytes(const rh_h5md *r)
{
    size_t b = 0;
    for (int k = 0; k < r->nel; k++)
        b += r->el[k].per * 8;
    return b * (size_t)r->pending + r->loglen;
}

/* The integer nearest to v (halves away from zero), without a call into libm.  |v| stays
 * far below 2^62: it counts boxes crossed. */
static inline double nearest(double v)
{
    return (double)(int64_t)(v + (v < 0.0 ? -0.5 : 0.5));
}

/* The periodic image of every particle at this sample into img[N][2], from its position
 * pos[N][2] (both by tag), and the unwrapped positions kept for the next one.  The box's
 * rows are a = (L, 0) and b = (offset, L), so the unwrapped position is u = r + ix a + iy b.
 * The core does not count crossings; they are found here, at the samples only, from the
 * last sample's unwrapped position moved with the flow: u' = s u + (dgamma s u_y, 0), s the
 * box's change of scale (set-phi) and dgamma the strain since.  The image is the one that
 * puts r nearest to u'.  This assumes that between two samples no particle moves more than
 * half a box away from where the affine flow takes it (at a sample interval of 1 tau a disk
 * would need a speed relative to the flow of L/2 per tau); the offset's wrap into [0, L)
 * is absorbed in ix.  In tag order, so that every array is read and written in sequence:
 * 5 ns a disk measured here (N = 20000), 8.5 ns by slot with scattered accesses. */
static void track_images(rh_h5md *r, const rh_view *v, double strain, const double *pos,
                         int64_t *img)
{
    const double L = v->L, off = v->offset, inv = 1.0 / L;
    const double sc = r->have_prev ? L / r->prev_L : 1.0;
    const double dg = r->have_prev ? strain - r->prev_strain : 0.0;
    double *u = r->unwrapped;
    for (long g = 0; g < v->n; g++) {
        const double x = pos[2 * g], y = pos[2 * g + 1];
        double ix = 0.0, iy = 0.0;
        if (r->have_prev) {
            const double uy = sc * u[2 * g + 1], ux = sc * u[2 * g] + dg * uy;
            iy = nearest((uy - y) * inv);
            ix = nearest((ux - x - iy * off) * inv);
        }
        u[2 * g] = x + ix * L + iy * off;
        u[2 * g + 1] = y + iy * L;
        img[2 * g] = (int64_t)ix;
        img[2 * g + 1] = (int64_t)iy;
    }
    r->prev_L = L;
    r->prev_strain = strain;
    r->have_prev = 1;
}

static int take_sample(rh_h5md *r, const rh_sim *s)
{
    const rh_obs *o = rh_sim_obs(s);
    rh_view v;
    rh_sim_view(s, &v);
    size_t k = (size_t)r->pending;
    if (grow((void **)&r->pstep, &r->pcap, k + 1, sizeof *r->pstep) < 0 ||
        grow((void **)&r->ptime, &r->tcap, k + 1, sizeof *r->ptime) < 0)
        goto nomem;
    r->pstep[k] = o->step;
    r->ptime[k] = o->time;
    const double *pos = NULL; /* this sample's positions by tag: plan() puts them before image */
    for (int i = 0; i < r->nel; i++) {
        elem *e = &r->el[i];
        size_t bytes = e->per * 8;
        if (grow((void **)&e->buf, &e->cap, (k + 1) * bytes, 1) < 0) goto nomem;
        unsigned char *dst = e->buf + k * bytes;
        double *d = (double *)(void *)dst;
        switch (e->src) {
        case SRC_OBS_D:
            memcpy(dst, (const char *)o + e->off, 8);
            break;
        case SRC_OBS_L: {
            int64_t l = *(const long *)(const void *)((const char *)o + e->off);
            memcpy(dst, &l, 8);
            break;
        }
        case SRC_TENSOR:
            d[0] = o->pxx, d[1] = o->pxy, d[2] = o->pyx, d[3] = o->pyy;
            break;
        case SRC_EDGES:
            d[0] = v.L, d[1] = 0.0, d[2] = v.offset, d[3] = v.L;
            break;
        case SRC_IMAGE:
            track_images(r, &v, o->strain, pos, (int64_t *)(void *)dst);
            break;
        case SRC_POS:
            for (long j = 0; j < v.n; j++) {
                d[2 * v.tag[j]] = v.x[j];
                d[2 * v.tag[j] + 1] = v.y[j];
            }
            pos = d;
            break;
        case SRC_VEL:
            for (long j = 0; j < v.n; j++) {
                d[2 * v.tag[j]] = v.vx[j];
                d[2 * v.tag[j] + 1] = v.vy[j];
            }
            break;
        case SRC_OMEGA:
            for (long j = 0; j < v.n; j++)
                d[v.tag[j]] = v.w[j];
            break;
        }
    }
    r->pending++;
    r->samples++;
    return 0;
nomem:
    return set_err(r, RH_ENOMEM, "out of memory holding samples for '%.200s'", r->path);
}

/* Extends d by k rows of `per` values and writes them from buf. */
static int write_rows(hid_t d, int rank, const hsize_t *shape, hsize_t at, hsize_t k, hid_t mtype,
                      const void *buf)
{
    hsize_t dims[3] = {at + k}, start[3] = {at}, count[3] = {k};
    for (int j = 0; j < rank; j++)
        dims[j + 1] = count[j + 1] = shape[j], start[j + 1] = 0;
    if (H5Dset_extent(d, dims) < 0) return -1;
    hid_t fs = H5Dget_space(d);
    hid_t ms = H5Screate_simple(rank + 1, count, NULL);
    int ok = fs >= 0 && ms >= 0 &&
             H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) >= 0 &&
             H5Dwrite(d, mtype, ms, fs, H5P_DEFAULT, buf) >= 0;
    if (ms >= 0) H5Sclose(ms);
    if (fs >= 0) H5Sclose(fs);
    return ok ? 0 : -1;
}

static int batch(rh_h5md *r)
{
    if (r->io_failed) return r->rc;
    hsize_t at = (hsize_t)r->written, k = (hsize_t)r->pending;
    int space = reserve(r, pending_bytes(r));
    if (space) {
        r->io_failed = 1;
        r->rc = 0; /* an I/O error outranks an earlier one */
        return set_err(r, RH_EIO,
                       "writing '%.200s' failed: %s (%ld samples in the file): recording stopped",
                       r->path, strerror(space), r->written);
    }
    int ok = 1;
    if (k > 0) {
        for (int i = 0; i < r->nel && ok; i++) {
            elem *e = &r->el[i];
            hid_t mt =
                e->src == SRC_OBS_L || e->src == SRC_IMAGE ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
            ok = write_rows(e->value, e->rank, e->shape, at, k, mt, e->buf) == 0 &&
                 H5Dflush(e->value) >= 0;
        }
        /* step and time last: a sample counts once its step is in the file */
        ok = ok && write_rows(r->time, 0, NULL, at, k, H5T_NATIVE_DOUBLE, r->ptime) == 0 &&
             H5Dflush(r->time) >= 0 &&
             write_rows(r->step, 0, NULL, at, k, H5T_NATIVE_INT64, r->pstep) == 0 &&
             H5Dflush(r->step) >= 0;
    }
    if (ok && r->nlog > 0) {
        ok = write_rows(r->log, 0, NULL, (hsize_t)r->logwritten, r->loglen, H5T_NATIVE_CHAR,
                        r->logbuf) == 0 &&
             write_rows(r->logstep, 0, NULL, (hsize_t)r->loglines, r->nlog, H5T_NATIVE_INT64,
                        r->logsteps) == 0;
    }
    ok = ok && H5Fflush(r->file, H5F_SCOPE_LOCAL) >= 0;
    r->last_flush = now_s();
    if (!ok) {
        int e = rh_h5__errno();
        r->io_failed = 1;
        r->rc = 0; /* an I/O error outranks an earlier one */
        if (e)
            return set_err(r, RH_EIO, "writing '%.200s' failed: %s: recording stopped", r->path,
                           strerror(e));
        return set_err(r, RH_EIO, "writing '%.200s' failed: recording stopped", r->path);
    }
    r->written += r->pending;
    r->pending = 0;
    r->logwritten += (long)r->loglen;
    r->loglines += (long)r->nlog;
    r->loglen = 0;
    r->nlog = 0;
    return 0;
}

int rh_h5md_append(rh_h5md *r, const rh_sim *s)
{
    if (r->rc < 0) return r->rc;
    const rh_obs *o = rh_sim_obs(s);
    if (rh_sim_params(s)->n != r->n)
        return set_err(r, RH_ESTATE, "the sample now has %ld disks, the recording %ld: stopped",
                       rh_sim_params(s)->n, r->n);
    if (o->step < r->last_step)
        return set_err(r, RH_ESTATE,
                       "the sample's step went back (%ld after %ld): a new sample; recording "
                       "stopped",
                       o->step, r->last_step);
    r->cur_step = o->step;
    if (o->step % r->every == 0 && o->step != r->last_step) {
        int rc = take_sample(r, s);
        if (rc < 0) return rc;
        r->last_step = o->step;
    }
    if (r->pending > 0 || r->nlog > 0) {
        int due = (r->flush_every > 0 && r->pending >= r->flush_every) ||
                  pending_bytes(r) >= MAX_PENDING || now_s() - r->last_flush >= r->flush_seconds;
        if (due) return batch(r);
    }
    return 0;
}

int rh_h5md_flush(rh_h5md *r)
{
    if (r->rc < 0) return r->rc;
    if (r->pending == 0 && r->nlog == 0) return 0;
    return batch(r);
}

int rh_h5md_log(rh_h5md *r, const char *line)
{
    size_t len = strnlen(line, LOG_LINE_MAX);
    if (grow((void **)&r->logbuf, &r->logcap, r->loglen + len + 1, 1) < 0 ||
        grow((void **)&r->logsteps, &r->logscap, r->nlog + 1, sizeof *r->logsteps) < 0)
        return RH_ENOMEM;
    for (size_t i = 0; i < len; i++) {
        char ch = line[i];
        r->logbuf[r->loglen++] = ch == '\n' || ch == '\r' ? ' ' : ch;
    }
    r->logbuf[r->loglen++] = '\n';
    r->logsteps[r->nlog++] = r->cur_step;
    return 0;
}

int rh_h5md_close(rh_h5md *r, char *why, size_t whylen)
{
    return rh_h5md_close_counted(r, NULL, why, whylen);
}

int rh_h5md_close_counted(rh_h5md *r, long *in_file, char *why, size_t whylen)
{
    if (in_file) *in_file = 0;
    if (!r) return 0;
    if (!r->io_failed && (r->pending > 0 || r->nlog > 0)) batch(r); /* also after RH_ESTATE */
    if (in_file) *in_file = r->written;
    close_ids(r);
    if (H5Fclose(r->file) < 0) set_err(r, RH_EIO, "closing '%.200s' failed", r->path);
    int rc = r->rc;
    if (rc < 0) snprintf(why, whylen, "%s", r->err);
    free_rec(r);
    return rc;
}

long rh_h5md_samples(const rh_h5md *r)
{
    return r->samples;
}

long rh_h5md_written(const rh_h5md *r)
{
    return r->written;
}

const char *rh_h5md_path(const rh_h5md *r)
{
    return r->path;
}

const char *rh_h5md_error(const rh_h5md *r)
{
    return r->err;
}
