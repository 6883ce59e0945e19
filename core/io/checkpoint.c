/* Checkpoints (see checkpoint.h; every group, attribute and dataset is listed in
 * docs/files.md).
 *
 * Save and load walk the same list of items, in the same order, through one set of
 * helpers that either write an item or read it back (ck_*): the two directions cannot
 * drift apart.  Every item's name and native bytes go into a 64-bit FNV-1a hash; save
 * stores it as the root attribute `checksum`, load recomputes it from what it read and
 * refuses the file when they differ.  HDF5's own metadata checksums (file format >= 1.8
 * objects) catch damage to the structure; the FNV hash catches damage to the raw data,
 * which HDF5 does not checksum.
 *
 * Load fills a sample made by rh_sim_new from the stored parameters, then checks that the
 * state is one the simulator can run without going out of bounds (tags a permutation, the
 * neighbour list's offsets and partners in range, ...), even for a file whose checksum was
 * forged.  Only then does the caller see anything. */
#include "checkpoint.h"

#include <hdf5.h>

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "error.h"
#include "h5md.h"
#include "isolate.h"
#include "state.h"

_Static_assert(sizeof(long) == 8, "long is stored as a 64-bit integer");
/* The lists below name every field of rh_obs, rh_prog and rh_switch: a new field must be
 * added to them (and to docs/files.md) before this assertion is updated. */
_Static_assert(sizeof(rh_obs) == 26 * 8, "rh_obs changed: update obs_fields in checkpoint.c");
_Static_assert(sizeof(rh_prog) == 47 * 8, "rh_prog changed: update prog_fields in checkpoint.c");
_Static_assert(sizeof(rh_switch) == 33 * 8, "rh_switch changed: update sw_fields in checkpoint.c");

enum { CK_SAVE, CK_LOAD };

typedef struct ck {
    int mode;
    int rc;
    uint64_t h;
    const char *path;
    const char *grp; /* group being walked, for messages */
    char *why;
    size_t whylen;
} ck;

static void fail(ck *c, int code, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void fail(ck *c, int code, const char *fmt, ...)
{
    if (c->rc < 0) return;
    c->rc = code;
    char msg[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* what the system said, when a write below HDF5 failed: "No space left on device" */
    int e = c->mode == CK_SAVE ? rh_h5__errno() : 0;
    if (e)
        snprintf(c->why, c->whylen, "cannot write checkpoint '%.200s': %s (%s)", c->path,
                 strerror(e), msg);
    else if (c->mode == CK_SAVE)
        snprintf(c->why, c->whylen, "cannot write checkpoint '%.200s': %s", c->path, msg);
    else if (code == RH_ENOMEM)
        snprintf(c->why, c->whylen, "loading '%.200s': %s", c->path, msg);
    else
        snprintf(c->why, c->whylen, "'%.200s' is not a usable checkpoint: %s", c->path, msg);
}

static void hash(ck *c, const void *p, size_t n)
{
    const unsigned char *b = p;
    uint64_t h = c->h;
    for (size_t i = 0; i < n; i++) {
        h ^= b[i];
        h *= 0x100000001b3ULL;
    }
    c->h = h;
}

static void hash_name(ck *c, const char *name)
{
    hash(c, name, strlen(name) + 1);
}

/* ---- one item each way ---- */

static hid_t ck_group(ck *c, hid_t parent, const char *name)
{
    if (c->rc < 0) return H5I_INVALID_HID;
    hid_t g = c->mode == CK_SAVE ? H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)
                                 : H5Gopen2(parent, name, H5P_DEFAULT);
    if (g < 0) {
        fail(c, RH_EIO, "group '%s' %s", name, c->mode == CK_SAVE ? "not created" : "missing");
        return H5I_INVALID_HID;
    }
    c->grp = name;
    hash_name(c, name);
    return g;
}

static void ck_close_group(ck *c, hid_t g)
{
    if (g >= 0 && H5Gclose(g) < 0) fail(c, RH_EIO, "closing group '%s'", c->grp);
}

/* Memory and file types for 'd' double, 'l' long (64 bit), 'i' int (32 bit), 'n' int32_t,
 * 'b' byte. */
static hid_t mem_type(int t)
{
    switch (t) {
    case 'd':
        return H5T_NATIVE_DOUBLE;
    case 'l':
        return H5T_NATIVE_LONG;
    case 'i':
        return H5T_NATIVE_INT;
    case 'n':
        return H5T_NATIVE_INT32;
    default:
        return H5T_NATIVE_UINT8;
    }
}

static hid_t file_type(int t)
{
    switch (t) {
    case 'd':
        return H5T_IEEE_F64LE;
    case 'l':
        return H5T_STD_I64LE;
    case 'i':
    case 'n':
        return H5T_STD_I32LE;
    default:
        return H5T_STD_U8LE;
    }
}

static size_t type_size(int t)
{
    return t == 'd' || t == 'l' ? 8 : t == 'b' ? 1 : 4;
}

/* The stored type must be of the expected class and size: a conversion would hide a file
 * that was not written by us. */
static int type_ok(hid_t ft, int t)
{
    H5T_class_t cl = H5Tget_class(ft);
    size_t sz = H5Tget_size(ft);
    if (t == 'd') return cl == H5T_FLOAT && sz == 8;
    return cl == H5T_INTEGER && sz == type_size(t);
}

/* A scalar attribute `name` of g. */
static void ck_scalar(ck *c, hid_t g, const char *name, int t, void *v)
{
    if (c->rc < 0) return;
    hid_t a = H5I_INVALID_HID, sp = H5I_INVALID_HID, ft = H5I_INVALID_HID;
    if (c->mode == CK_SAVE) {
        if ((sp = H5Screate(H5S_SCALAR)) < 0 ||
            (a = H5Acreate2(g, name, file_type(t), sp, H5P_DEFAULT, H5P_DEFAULT)) < 0 ||
            H5Awrite(a, mem_type(t), v) < 0)
            fail(c, RH_EIO, "attribute %s/%s not written", c->grp, name);
    } else {
        if ((a = H5Aopen(g, name, H5P_DEFAULT)) < 0) {
            fail(c, RH_EIO, "attribute %s/%s missing", c->grp, name);
        } else if ((sp = H5Aget_space(a)) < 0 || H5Sget_simple_extent_type(sp) != H5S_SCALAR ||
                   (ft = H5Aget_type(a)) < 0 || !type_ok(ft, t)) {
            fail(c, RH_EIO, "attribute %s/%s has the wrong type or shape", c->grp, name);
        } else if (H5Aread(a, mem_type(t), v) < 0) {
            fail(c, RH_EIO, "attribute %s/%s unreadable", c->grp, name);
        }
    }
    if (ft >= 0) H5Tclose(ft);
    if (sp >= 0) H5Sclose(sp);
    if (a >= 0 && H5Aclose(a) < 0) fail(c, RH_EIO, "attribute %s/%s not closed", c->grp, name);
    if (c->rc < 0) return;
    hash_name(c, name);
    hash(c, v, type_size(t));
}

/* A 1-D dataset `name` of *count elements.  On load with alloc, *buf is allocated (at
 * least one element, so that a list of zero pairs still has an array); with *count ==
 * SIZE_MAX the stored length is taken (up to maxlen). */
static void ck_array(ck *c, hid_t g, const char *name, int t, void **buf, size_t *count, int alloc,
                     size_t maxlen)
{
    if (c->rc < 0) return;
    hid_t d = H5I_INVALID_HID, sp = H5I_INVALID_HID, ft = H5I_INVALID_HID;
    size_t es = type_size(t);
    if (c->mode == CK_SAVE) {
        hsize_t dims[1] = {*count};
        if ((sp = H5Screate_simple(1, dims, NULL)) < 0 ||
            (d = H5Dcreate2(g, name, file_type(t), sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)) <
                0 ||
            (*count > 0 && H5Dwrite(d, mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, *buf) < 0))
            fail(c, RH_EIO, "dataset %s/%s not written", c->grp, name);
    } else {
        hsize_t dims[1] = {0};
        if ((d = H5Dopen2(g, name, H5P_DEFAULT)) < 0) {
            fail(c, RH_EIO, "dataset %s/%s missing", c->grp, name);
        } else if ((sp = H5Dget_space(d)) < 0 || H5Sget_simple_extent_ndims(sp) != 1 ||
                   H5Sget_simple_extent_dims(sp, dims, NULL) != 1 || (ft = H5Dget_type(d)) < 0 ||
                   !type_ok(ft, t)) {
            fail(c, RH_EIO, "dataset %s/%s has the wrong type or shape", c->grp, name);
        } else if (*count == SIZE_MAX ? dims[0] > maxlen : dims[0] != *count) {
            fail(c, RH_EIO, "dataset %s/%s holds %llu elements, expected %zu", c->grp, name,
                 (unsigned long long)dims[0], *count == SIZE_MAX ? maxlen : *count);
        } else {
            *count = (size_t)dims[0];
            if (alloc && !(*buf = calloc(*count ? *count : 1, es)))
                fail(c, RH_ENOMEM, "no memory for %s/%s (%zu elements)", c->grp, name, *count);
            else if (*count > 0 && H5Dread(d, mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, *buf) < 0)
                fail(c, RH_EIO, "dataset %s/%s unreadable", c->grp, name);
        }
    }
    if (ft >= 0) H5Tclose(ft);
    if (sp >= 0) H5Sclose(sp);
    if (d >= 0 && H5Dclose(d) < 0) fail(c, RH_EIO, "dataset %s/%s not closed", c->grp, name);
    if (c->rc < 0) return;
    uint64_t n64 = *count;
    hash_name(c, name);
    hash(c, &n64, sizeof n64);
    hash(c, *buf, *count * es);
}

/* A fixed-length string: attribute (dataset == 0) or scalar dataset.  Save writes *s;
 * load allocates *s.  Strings longer than maxlen are refused on load. */
static void ck_string(ck *c, hid_t g, const char *name, char **s, int dataset, size_t maxlen)
{
    if (c->rc < 0) return;
    hid_t o = H5I_INVALID_HID, sp = H5I_INVALID_HID, ft = H5I_INVALID_HID;
    hid_t mt = H5I_INVALID_HID;
    const char *what = dataset ? "dataset" : "attribute";
    if (c->mode == CK_SAVE) {
        size_t len = strlen(*s);
        if ((ft = H5Tcopy(H5T_C_S1)) < 0 || H5Tset_size(ft, len + 1) < 0 ||
            H5Tset_strpad(ft, H5T_STR_NULLTERM) < 0 || (sp = H5Screate(H5S_SCALAR)) < 0) {
            fail(c, RH_EIO, "string type for %s/%s", c->grp, name);
        } else if (dataset) {
            if ((o = H5Dcreate2(g, name, ft, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)) < 0 ||
                H5Dwrite(o, ft, H5S_ALL, H5S_ALL, H5P_DEFAULT, *s) < 0)
                fail(c, RH_EIO, "%s %s/%s not written", what, c->grp, name);
        } else {
            if ((o = H5Acreate2(g, name, ft, sp, H5P_DEFAULT, H5P_DEFAULT)) < 0 ||
                H5Awrite(o, ft, *s) < 0)
                fail(c, RH_EIO, "%s %s/%s not written", what, c->grp, name);
        }
    } else {
        o = dataset ? H5Dopen2(g, name, H5P_DEFAULT) : H5Aopen(g, name, H5P_DEFAULT);
        size_t sz = 0;
        if (o < 0) {
            fail(c, RH_EIO, "%s %s/%s missing", what, c->grp, name);
        } else if ((sp = dataset ? H5Dget_space(o) : H5Aget_space(o)) < 0 ||
                   H5Sget_simple_extent_type(sp) != H5S_SCALAR ||
                   (ft = dataset ? H5Dget_type(o) : H5Aget_type(o)) < 0 ||
                   H5Tget_class(ft) != H5T_STRING || H5Tis_variable_str(ft) != 0 ||
                   (sz = H5Tget_size(ft)) == 0) {
            fail(c, RH_EIO, "%s %s/%s is not a fixed-length string", what, c->grp, name);
        } else if (sz - 1 > maxlen) {
            fail(c, RH_EIO, "%s %s/%s is longer than %zu bytes", what, c->grp, name, maxlen);
        } else if (!(*s = calloc(sz + 1, 1))) {
            fail(c, RH_ENOMEM, "no memory for %s/%s (%zu bytes)", c->grp, name, sz);
        } else if ((mt = H5Tcopy(H5T_C_S1)) < 0 || H5Tset_size(mt, sz) < 0 ||
                   H5Tset_strpad(mt, H5T_STR_NULLTERM) < 0 ||
                   (dataset ? H5Dread(o, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, *s)
                            : H5Aread(o, mt, *s)) < 0) {
            fail(c, RH_EIO, "%s %s/%s unreadable", what, c->grp, name);
        }
    }
    if (mt >= 0) H5Tclose(mt);
    if (ft >= 0) H5Tclose(ft);
    if (sp >= 0) H5Sclose(sp);
    if (o >= 0 && (dataset ? H5Dclose(o) : H5Aclose(o)) < 0)
        fail(c, RH_EIO, "%s %s/%s not closed", what, c->grp, name);
    if (c->rc < 0) return;
    hash_name(c, name);
    hash(c, *s, strlen(*s) + 1);
}

/* A string into/out of a fixed buffer. */
static void ck_string_buf(ck *c, hid_t g, const char *name, char *buf, size_t cap)
{
    if (c->mode == CK_SAVE) {
        ck_string(c, g, name, &buf, 0, cap - 1);
        return;
    }
    char *s = NULL;
    ck_string(c, g, name, &s, 0, cap - 1);
    if (s) snprintf(buf, cap, "%s", s);
    free(s);
}

/* ---- parameters ---- */

/* Parameters added after checkpoints were first written, with the format that added
 * each.  A file of an older format was written before the parameter existed, when the code
 * did what its default does: it loads with the default (p holds the defaults on load). */
static const struct {
    const char *name;
    int format;
} later_params[] = {{"spring", 3}};

static int added_after(const char *name, int version)
{
    for (size_t q = 0; q < sizeof later_params / sizeof later_params[0]; q++)
        if (strcmp(later_params[q].name, name) == 0) return version < later_params[q].format;
    return 0;
}

static void ck_params(ck *c, hid_t f, rh_params *p, int version)
{
    hid_t g = ck_group(c, f, "parameters");
    long count = 0;
    rh_params def;
    rh_params_default(&def);
    for (const rh_param_desc *d = rh_params_table(); d->name && c->rc == 0; d++, count++) {
        char *base = (char *)p + d->offset;
        if (added_after(d->name, version)) { /* not in a file of this format */
            if (c->mode == CK_SAVE &&
                memcmp(base, (char *)&def + d->offset, d->type == 'e' ? sizeof(int) : 8) != 0)
                fail(c, RH_EIO, "parameter %s is not its default: format %d cannot hold it",
                     d->name, version);
            count--;
            continue;
        }
        hash_name(c, d->name);
        if (c->mode == CK_SAVE) {
            if (rh_h5__param_write(g, d, p) < 0) fail(c, RH_EIO, "parameter %s", d->name);
            if (d->type == 'e')
                hash_name(c, d->names[*(int *)base]);
            else
                hash(c, base, 8);
            continue;
        }
        hid_t ds = H5Dopen2(g, d->name, H5P_DEFAULT);
        hid_t ft = ds >= 0 ? H5Dget_type(ds) : H5I_INVALID_HID;
        if (ds < 0 || ft < 0) {
            fail(c, RH_EIO, "parameter %s missing", d->name);
        } else if (d->type == 'e') {
            char val[64] = "";
            hid_t mt = H5Tcopy(H5T_C_S1);
            size_t sz = H5Tget_size(ft);
            if (H5Tget_class(ft) != H5T_STRING || H5Tis_variable_str(ft) != 0 || sz == 0 ||
                sz >= sizeof val || mt < 0 || H5Tset_size(mt, sz) < 0 ||
                H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, val) < 0) {
                fail(c, RH_EIO, "parameter %s unreadable", d->name);
            } else {
                int found = -1;
                for (int i = 0; d->names[i]; i++)
                    if (strcmp(d->names[i], val) == 0) found = i;
                if (found < 0)
                    fail(c, RH_EIO, "parameter %s='%.32s' is not one this build knows", d->name,
                         val);
                else
                    *(int *)base = found;
                hash_name(c, val);
            }
            if (mt >= 0) H5Tclose(mt);
        } else {
            int t = d->type == 'l' ? 'l' : 'd';
            if (!type_ok(ft, t) ||
                H5Dread(ds, mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, base) < 0)
                fail(c, RH_EIO, "parameter %s unreadable", d->name);
            hash(c, base, 8);
        }
        if (ft >= 0) H5Tclose(ft);
        if (ds >= 0) H5Dclose(ds);
    }
    if (c->mode == CK_LOAD && c->rc == 0) {
        H5G_info_t info;
        if (H5Gget_info(g, &info) < 0)
            fail(c, RH_EIO, "group parameters unreadable");
        else if ((long)info.nlinks != count)
            fail(c, RH_EIO,
                 "it holds %llu parameters, this build knows %ld: written by another version",
                 (unsigned long long)info.nlinks, count);
    }
    ck_close_group(c, g);
}

/* ---- the state ---- */

typedef struct field {
    const char *name;
    int type; /* 'd', 'l', 'i' */
    size_t off;
} field;

#define FD(s, f)                                                                                   \
    {                                                                                              \
#f, 'd', offsetof(s, f)                                                                    \
    }
#define FL(s, f)                                                                                   \
    {                                                                                              \
#f, 'l', offsetof(s, f)                                                                    \
    }
#define FI(s, f)                                                                                   \
    {                                                                                              \
#f, 'i', offsetof(s, f)                                                                    \
    }
static const field obs_fields[] = {
    FL(rh_obs, step),         FD(rh_obs, time),        FD(rh_obs, strain),
    FD(rh_obs, gdot),         FD(rh_obs, offset),      FD(rh_obs, pxx),
    FD(rh_obs, pyy),          FD(rh_obs, pxy),         FD(rh_obs, pyx),
    FD(rh_obs, sxy),          FD(rh_obs, p),           FD(rh_obs, n1),
    FD(rh_obs, ekin),         FD(rh_obs, erot),        FD(rh_obs, eel),
    FD(rh_obs, etot),         FD(rh_obs, power),       FD(rh_obs, diss_drag),
    FD(rh_obs, diss_dashpot), FD(rh_obs, diss_fric),   FL(rh_obs, ncontact),
    FL(rh_obs, nslide),       FD(rh_obs, z),           FD(rh_obs, frac_slide),
    FD(rh_obs, dv2),          FD(rh_obs, max_overlap),
};
static const field prog_fields[] = {
    FI(rh_prog, kind),
    FI(rh_prog, until),
    FD(rh_prog, amount),
    FL(rh_prog, start_step),
    FD(rh_prog, start_strain),
    FD(rh_prog, start_time),
    FD(rh_prog, from),
    FD(rh_prog, to),
    FI(rh_prog, logramp),
    /* the motor of stress control and the oscillation (core/model/include/control.h) */
    FD(rh_prog, ctrl.tau),
    FD(rh_prog, ctrl.gamma),
    FD(rh_prog, ctrl.rate_max),
    FD(rh_prog, ctrl.rate_min),
    FD(rh_prog, ctrl.target),
    FD(rh_prog, ctrl.lnrate),
    FD(rh_prog, ctrl.lnslow),
    FD(rh_prog, ctrl.eslow),
    FD(rh_prog, ctrl.sigma_f),
    FD(rh_prog, ctrl.e),
    FD(rh_prog, ctrl.shifted),
    FI(rh_prog, ctrl.motor),
    FI(rh_prog, ctrl.changed),
    FD(rh_prog, ctrl.ref),
    FI(rh_prog, ctrl.dir),
    FD(rh_prog, osc.gamma0),
    FD(rh_prog, osc.omega),
    FL(rh_prog, osc.period),
    FL(rh_prog, osc.cycles),
    FL(rh_prog, osc.skip),
    FL(rh_prog, osc.done),
    FD(rh_prog, osc.cs1),
    FD(rh_prog, osc.cc1),
    FD(rh_prog, osc.cs3),
    FD(rh_prog, osc.cc3),
    FD(rh_prog, osc.cs5),
    FD(rh_prog, osc.cc5),
    FD(rh_prog, osc.csum),
    FL(rh_prog, osc.ncycles),
    FD(rh_prog, osc.sum_gp),
    FD(rh_prog, osc.sum_gp2),
    FD(rh_prog, osc.sum_gpp),
    FD(rh_prog, osc.sum_gpp2),
    FD(rh_prog, osc.s1),
    FD(rh_prog, osc.c1),
    FD(rh_prog, osc.s3),
    FD(rh_prog, osc.c3),
    FD(rh_prog, osc.s5),
    FD(rh_prog, osc.c5),
    FD(rh_prog, osc.ssum),
};
/* dwell[RH_SW_FLUID] and dwell[RH_SW_SOLID] as dwell_fluid.NAME and dwell_solid.NAME */
#define FW(t, st, idx, f)                                                                          \
    {                                                                                              \
        "dwell_" st "." #f, t, offsetof(rh_switch, dwell[idx].f)                                   \
    }
#define DWELL(st, idx)                                                                             \
    FW('l', st, idx, count), FW('d', st, idx, sum_strain), FW('d', st, idx, sum_strain2),          \
        FW('d', st, idx, sum_time), FW('d', st, idx, sum_time2), FW('d', st, idx, occupied)
static const field sw_fields[] = {
    FI(rh_switch, on),           FI(rh_switch, var),          FD(rh_switch, low),
    FD(rh_switch, high),         FD(rh_switch, smooth),       FD(rh_switch, ema),
    FL(rh_switch, fed),          FI(rh_switch, state),        FI(rh_switch, counted),
    FL(rh_switch, since_step),   FD(rh_switch, since_strain), FD(rh_switch, since_time),
    FL(rh_switch, last_step),    FD(rh_switch, last_strain),  FD(rh_switch, last_time),
    FL(rh_switch, first_step),   FD(rh_switch, first_strain), FD(rh_switch, first_time),
    FL(rh_switch, switches),     FL(rh_switch, to_solid),     FL(rh_switch, to_fluid),
    FD(rh_switch, left_strain),  FD(rh_switch, left_time),    DWELL("fluid", RH_SW_FLUID),
    DWELL("solid", RH_SW_SOLID),
};
#undef DWELL
#undef FW
#undef FD
#undef FL
#undef FI

/* Fields of the lists above added after their group was first written, with the format
 * that added each: a file of an older format does not hold them (see ck_prog_defaults). */
static const struct {
    const char *name;
    int format;
} later_fields[] = {{"ctrl.ref", 4}, {"ctrl.dir", 4}};

static int field_added_after(const char *name, int version)
{
    for (size_t q = 0; q < sizeof later_fields / sizeof later_fields[0]; q++)
        if (strcmp(later_fields[q].name, name) == 0) return version < later_fields[q].format;
    return 0;
}

static void ck_fields(ck *c, hid_t g, const field *fl, size_t n, void *base, int version)
{
    for (size_t i = 0; i < n; i++)
        if (!field_added_after(fl[i].name, version))
            ck_scalar(c, g, fl[i].name, fl[i].type, (char *)base + fl[i].off);
}

/* A programme of a format before 4 was run by a motor that only turned forward (its
 * targets were >= 0): direction +1, and the stress scale of its relative error the one the
 * programme's start sets (rh_ctrl: the target's magnitude, else the filtered stress). */
static void ck_prog_defaults(ck *c, rh_prog *g, int version)
{
    if (version >= 4) return;
    if (c->mode == CK_SAVE) {
        if ((g->kind == RH_PROG_STRESS || g->kind == RH_PROG_STRESS_RAMP) &&
            (g->ctrl.dir != 1 || g->ctrl.target < 0))
            fail(c, RH_EIO, "a motor turning backwards: format %d cannot hold it", version);
        return;
    }
    g->ctrl.dir = 1;
    g->ctrl.ref = g->ctrl.target != 0 ? fabs(g->ctrl.target) : fabs(g->ctrl.sigma_f);
}

/* The persistent part of struct rh_sim (state.h), in this order. */
static void ck_state(ck *c, hid_t f, rh_sim *s, int version)
{
    hid_t g = ck_group(c, f, "state");
    long n = s->n;
    ck_scalar(c, g, "n", 'l', &n);
    if (c->mode == CK_LOAD && c->rc == 0 && n != s->n)
        fail(c, RH_EIO, "state/n=%ld but parameter n=%ld", n, s->n);
    ck_scalar(c, g, "prepared", 'i', &s->prepared);
    ck_scalar(c, g, "L", 'd', &s->L);
    ck_scalar(c, g, "offset", 'd', &s->offset);
    ck_scalar(c, g, "gdot", 'd', &s->gdot);
    ck_scalar(c, g, "step", 'l', &s->step);
    ck_scalar(c, g, "time", 'd', &s->time);
    ck_scalar(c, g, "time_c", 'd', &s->time_c);
    ck_scalar(c, g, "strain", 'd', &s->strain);
    ck_scalar(c, g, "strain_c", 'd', &s->strain_c);
    struct {
        const char *name;
        double **a;
    } arrays[] = {{"x", &s->x},       {"y", &s->y},      {"vx", &s->vx},   {"vy", &s->vy},
                  {"w", &s->w},       {"fx", &s->fx},    {"fy", &s->fy},   {"tq", &s->tq},
                  {"ax", &s->ax},     {"ay", &s->ay},    {"rad", &s->rad}, {"mass", &s->mass},
                  {"minv", &s->minv}, {"iinv", &s->iinv}};
    for (size_t i = 0; i < sizeof arrays / sizeof *arrays; i++) {
        size_t cnt = (size_t)s->n;
        ck_array(c, g, arrays[i].name, 'd', (void **)arrays[i].a, &cnt, 0, 0);
    }
    size_t cnt = (size_t)s->n;
    ck_array(c, g, "tag", 'l', (void **)&s->tag, &cnt, 0, 0);
    ck_close_group(c, g);

    /* the neighbour list, exactly: same pairs in the same slots, same springs, same
     * rebuild bookkeeping, so the continued run rebuilds at the same steps */
    rh_nlist *nl = &s->nl;
    g = ck_group(c, f, "nlist");
    int springs = nl->hx != NULL;
    ck_scalar(c, g, "npairs", 'l', &nl->npairs);
    ck_scalar(c, g, "rlist", 'd', &nl->rlist);
    ck_scalar(c, g, "strain_since", 'd', &nl->strain_since);
    ck_scalar(c, g, "dmax2", 'd', &nl->dmax2);
    ck_scalar(c, g, "nbuild", 'l', &nl->nbuild);
    ck_scalar(c, g, "springs", 'i', &springs);
    if (c->mode == CK_LOAD && c->rc == 0) {
        double maxpairs = 0.5 * (double)s->n * (double)(s->n - 1);
        if (nl->npairs < 0 || (double)nl->npairs > maxpairs)
            fail(c, RH_EIO, "nlist/npairs=%ld out of range", nl->npairs);
        else if (springs != (s->p.mu > 0))
            fail(c, RH_EIO, "nlist/springs=%d does not match mu=%g", springs, s->p.mu);
    }
    cnt = (size_t)s->n + 1;
    ck_array(c, g, "start", 'l', (void **)&nl->start, &cnt, 0, 0);
    size_t np = (size_t)(nl->npairs > 0 ? nl->npairs : 0);
    if (c->mode == CK_SAVE) {
        ck_array(c, g, "nbr", 'n', (void **)&nl->nbr, &np, 0, 0);
        if (springs) {
            ck_array(c, g, "hx", 'd', (void **)&nl->hx, &np, 0, 0);
            ck_array(c, g, "hy", 'd', (void **)&nl->hy, &np, 0, 0);
        }
    } else if (c->rc == 0) {
        /* replace the sample's (empty) pair arrays by arrays of exactly npairs */
        void *nbr = NULL, *hx = NULL, *hy = NULL;
        ck_array(c, g, "nbr", 'n', &nbr, &np, 1, 0);
        if (springs) {
            ck_array(c, g, "hx", 'd', &hx, &np, 1, 0);
            ck_array(c, g, "hy", 'd', &hy, &np, 1, 0);
        }
        free(nl->nbr);
        free(nl->hx);
        free(nl->hy);
        nl->nbr = nbr;
        nl->hx = hx;
        nl->hy = hy;
        nl->cap = np > 0 ? (long)np : 1;
        if (c->rc == 0 && (!nl->nbr || (springs && (!nl->hx || !nl->hy))))
            fail(c, RH_EIO, "neighbour list incomplete");
    }
    ck_close_group(c, g);

    g = ck_group(c, f, "programme");
    ck_fields(c, g, prog_fields, sizeof prog_fields / sizeof *prog_fields, &s->prog, version);
    ck_prog_defaults(c, &s->prog, version);
    ck_close_group(c, g);
    g = ck_group(c, f, "obs");
    ck_fields(c, g, obs_fields, sizeof obs_fields / sizeof *obs_fields, &s->obs, version);
    ck_close_group(c, g);
}

static int cmp_key(const void *a, const void *b)
{
    const unsigned long long x = *(const unsigned long long *)a, y = *(const unsigned long long *)b;
    return (x > y) - (x < y);
}

/* What the simulator indexes with must be in range, whatever the file says. */
#define BAD(...)                                                                                   \
    do {                                                                                           \
        fail(c, RH_EIO, __VA_ARGS__);                                                              \
        return;                                                                                    \
    } while (0)
static void validate(ck *c, const rh_sim *s)
{
    if (c->rc < 0) return;
    const long n = s->n;
    const rh_nlist *nl = &s->nl;
    if (s->prepared != 1)
        BAD("state/prepared=%d: a checkpoint holds a prepared sample", s->prepared);
    if (!(isfinite(s->L) && s->L > 0)) BAD("state/L=%g invalid", s->L);
    /* the configuration: what import and set-phi would accept, the same check */
    char cwhy0[200];
    double phi = 0.0;
    if (rh_config_check(&s->p, n, s->L, s->x, s->y, s->rad, s->vx, s->vy, s->w, 1, &phi, cwhy0,
                        sizeof cwhy0) < 0)
        BAD("state: %s", cwhy0);
    if (!(fabs(phi - s->p.phi) <= 1e-9 * s->p.phi))
        BAD("parameter phi=%.17g but the state's disks cover %.17g of the box", s->p.phi, phi);
    if (!(s->offset >= 0 && s->offset < s->L)) BAD("state/offset=%g outside [0, L)", s->offset);
    if (s->step < 0) BAD("state/step=%ld negative", s->step);
    if (nl->nbuild < 0) BAD("nlist/nbuild negative");
    if (!(isfinite(nl->rlist) && isfinite(nl->dmax2) && isfinite(nl->strain_since)))
        BAD("nlist bookkeeping not finite");
    unsigned char *seen = calloc((size_t)n, 1);
    if (!seen) {
        fail(c, RH_ENOMEM, "no memory to check the tags");
        return;
    }
    for (long i = 0; i < n; i++) {
        long t = s->tag[i];
        if (t < 0 || t >= n || seen[t]) {
            free(seen);
            BAD("state/tag is not a permutation of 0..%ld", n - 1);
        }
        seen[t] = 1;
    }
    free(seen);
    for (long i = 0; i < n; i++)
        if (!(s->rad[i] > 0 && isfinite(s->rad[i]) && s->mass[i] > 0 && isfinite(s->mass[i])))
            BAD("particle slot %ld has a bad radius or mass", i);
    if (nl->start[0] != 0 || nl->start[n] != nl->npairs)
        BAD("nlist/start does not span the %ld pairs", nl->npairs);
    for (long i = 0; i < n; i++)
        if (nl->start[i + 1] < nl->start[i]) BAD("nlist/start decreases at slot %ld", i);
    for (long i = 0; i < n; i++) {
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++)
            if (nl->nbr[k] < 0 || nl->nbr[k] >= n)
                BAD("nlist/nbr[%ld]=%d out of range", k, (int)nl->nbr[k]);
            else if (nl->nbr[k] == i)
                BAD("nlist/nbr[%ld] pairs slot %ld with itself", k, i);
    }
    /* each pair once, whichever of its two slots owns it (neighbor.c) */
    unsigned long long *key = malloc((size_t)(nl->npairs ? nl->npairs : 1) * sizeof *key);
    if (!key) {
        fail(c, RH_ENOMEM, "no memory to check the pairs");
        return;
    }
    for (long i = 0; i < n; i++)
        for (long k = nl->start[i]; k < nl->start[i + 1]; k++) {
            const unsigned long long a = (unsigned long long)i, b = (unsigned long long)nl->nbr[k];
            key[k] = a < b ? a * (unsigned long long)n + b : b * (unsigned long long)n + a;
        }
    qsort(key, (size_t)nl->npairs, sizeof *key, cmp_key);
    for (long k = 1; k < nl->npairs; k++)
        if (key[k] == key[k - 1]) {
            const long a = (long)(key[k] / (unsigned long long)n),
                       b = (long)(key[k] % (unsigned long long)n);
            free(key);
            BAD("nlist lists the pair of slots %ld and %ld twice", a, b);
        }
    free(key);
    const rh_prog *g = &s->prog;
    if (g->kind < RH_PROG_IDLE || g->kind > RH_PROG_OSCILLATE || g->until < RH_UNTIL_STEPS ||
        g->until > RH_UNTIL_EVER)
        BAD("programme kind/until invalid");
    char cwhy[128];
    if ((g->kind == RH_PROG_STRESS || g->kind == RH_PROG_STRESS_RAMP) &&
        (rh_ctrl_check(&g->ctrl, cwhy, sizeof cwhy) < 0 || !isfinite(g->ctrl.lnrate) ||
         !isfinite(g->ctrl.sigma_f) || !isfinite(g->ctrl.lnslow) || !isfinite(g->ctrl.eslow) ||
         !(g->ctrl.ref >= 0 && isfinite(g->ctrl.ref)) || (g->ctrl.dir != 1 && g->ctrl.dir != -1)))
        BAD("programme/ctrl invalid");
    if (g->kind == RH_PROG_OSCILLATE &&
        (g->osc.period < RH_OSC_MIN_STEPS || g->osc.done < 0 || !(g->osc.gamma0 > 0)))
        BAD("programme/osc invalid");
}

/* A detector that set-switch could have made, whatever the file says: rh_switch_feed
 * indexes dwell[] with the state and divides by smooth. */
static void validate_switch(ck *c, const rh_ckpt_meta *md)
{
    if (c->rc < 0 || !md->have_switch) return;
    const rh_switch *w = &md->sw;
    if ((w->on != 0 && w->on != 1) || (w->counted != 0 && w->counted != 1))
        BAD("meta/switch/on=%d counted=%d: not 0 or 1", w->on, w->counted);
    if (w->var != RH_SW_SXY && w->var != RH_SW_RATE) BAD("meta/switch/var=%d invalid", w->var);
    if (w->state != RH_SW_UNKNOWN && w->state != RH_SW_FLUID && w->state != RH_SW_SOLID)
        BAD("meta/switch/state=%d invalid", w->state);
    if (w->fed < 0 || w->switches < 0 || w->dwell[0].count < 0 || w->dwell[1].count < 0)
        BAD("meta/switch counts negative");
    if (w->on && !(isfinite(w->low) && isfinite(w->high) && w->low < w->high && w->smooth >= 1 &&
                   w->smooth <= 1e9))
        BAD("meta/switch thresholds (low=%g high=%g smooth=%g) invalid", w->low, w->high,
            w->smooth);
}

/* ---- metadata and statistics ---- */

static void ck_measure(ck *c, hid_t f, const rh_meas *m, void **blob, size_t *blen)
{
    hid_t g = ck_group(c, f, "measure");
    int present = c->mode == CK_SAVE ? m != NULL : 0;
    ck_scalar(c, g, "present", 'i', &present);
    if (present && c->rc == 0) {
        if (c->mode == CK_SAVE) {
            *blen = rh_meas_blob_size(m);
            if (!(*blob = malloc(*blen)))
                fail(c, RH_ENOMEM, "no memory for the statistics");
            else if (rh_meas_blob_save(m, *blob, *blen) < 0)
                fail(c, RH_EIO, "statistics not serialised");
            ck_array(c, g, "blob", 'b', blob, blen, 0, 0);
        } else {
            *blen = SIZE_MAX;
            ck_array(c, g, "blob", 'b', blob, blen, 1, (size_t)1 << 30);
        }
    }
    ck_close_group(c, g);
}

/* The daemon's switching detector (format >= 2), a subgroup of meta: like the daemon state
 * words it belongs to the daemon, not to the sample.  Plain data (switch.h): every field by
 * its name, so the detector continues exactly where it was. */
static void ck_switch(ck *c, hid_t f, rh_ckpt_meta *meta)
{
    hid_t g = ck_group(c, f, "meta/switch");
    int present = c->mode == CK_SAVE ? meta->have_switch != 0 : 0;
    ck_scalar(c, g, "present", 'i', &present);
    if (present) /* no field of the detector was added later */
        ck_fields(c, g, sw_fields, sizeof sw_fields / sizeof *sw_fields, &meta->sw,
                  RH_CKPT_VERSION);
    if (c->mode == CK_LOAD) meta->have_switch = present != 0;
    ck_close_group(c, g);
}

static void ck_meta(ck *c, hid_t f, rh_ckpt_meta *meta, int format)
{
    hid_t g = ck_group(c, f, "meta");
    char *version = c->mode == CK_SAVE ? (char *)RHEOD_VERSION : NULL;
    if (c->mode == CK_SAVE) {
        ck_string(c, g, "software_version", &version, 0, 0);
    } else {
        ck_string(c, g, "software_version", &version, 0, sizeof meta->version - 1);
        if (version) snprintf(meta->version, sizeof meta->version, "%s", version);
        free(version);
    }
    ck_string_buf(c, g, "daemon_state", meta->state, sizeof meta->state);
    ck_scalar(c, g, "created", 'l', &meta->created);
    ck_string(c, g, "command_log", &meta->log, 1, (size_t)1 << 30);
    ck_close_group(c, g);
    /* format 1 has none: it loads with have_switch = 0 */
    if (format >= 2) ck_switch(c, f, meta);
}

/* ---- files ---- */

static int fsync_path(const char *p, int dir)
{
    int fd = open(p, O_RDONLY | (dir ? O_DIRECTORY : 0));
    if (fd < 0) return -1;
    int rc = fsync(fd);
    int e = errno;
    close(fd);
    errno = e;
    return rc;
}

static int root_attr_int(hid_t f, const char *name, int *v)
{
    hid_t a = H5Aopen(f, name, H5P_DEFAULT);
    if (a < 0) return -1;
    hid_t ft = H5Aget_type(a), sp = H5Aget_space(a);
    int ok = ft >= 0 && sp >= 0 && H5Tget_class(ft) == H5T_INTEGER &&
             H5Sget_simple_extent_type(sp) == H5S_SCALAR && H5Aread(a, H5T_NATIVE_INT, v) >= 0;
    if (ft >= 0) H5Tclose(ft);
    if (sp >= 0) H5Sclose(sp);
    H5Aclose(a);
    return ok ? 0 : -1;
}

static int root_attr_str(hid_t f, const char *name, char *buf, size_t cap)
{
    hid_t a = H5Aopen(f, name, H5P_DEFAULT);
    if (a < 0) return -1;
    hid_t ft = H5Aget_type(a), mt = H5I_INVALID_HID;
    size_t sz = ft >= 0 ? H5Tget_size(ft) : 0;
    int ok = ft >= 0 && H5Tget_class(ft) == H5T_STRING && H5Tis_variable_str(ft) == 0 && sz > 0 &&
             sz < cap && (mt = H5Tcopy(H5T_C_S1)) >= 0 && H5Tset_size(mt, sz) >= 0 &&
             H5Aread(a, mt, buf) >= 0;
    if (ok) buf[sz] = '\0';
    if (mt >= 0) H5Tclose(mt);
    if (ft >= 0) H5Tclose(ft);
    H5Aclose(a);
    return ok ? 0 : -1;
}

void rh_ckpt_meta_free(rh_ckpt_meta *meta)
{
    if (!meta) return;
    free(meta->log);
    meta->log = NULL;
}

static int save_format(const rh_sim *s, const rh_meas *m, const char *path,
                       const rh_ckpt_meta *meta, int version, char *why, size_t whylen)
{
    rh_h5__quiet();
    H5Eclear2(H5E_DEFAULT); /* fail() reads the errno of the failure at hand, no older one */
    ck c = {CK_SAVE, 0, 0xcbf29ce484222325ULL, path, "/", why, whylen};
    if (!rh_sim_prepared(s)) {
        snprintf(why, whylen, "no prepared sample to save");
        return RH_ESTATE;
    }
    char tmp[PATH_MAX];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp) {
        fail(&c, RH_EIO, "path too long");
        return c.rc;
    }
    rh_ckpt_meta md;
    memset(&md, 0, sizeof md);
    if (meta) {
        snprintf(md.state, sizeof md.state, "%s", meta->state);
        md.log = meta->log;
        md.have_switch = meta->have_switch;
        md.sw = meta->sw;
    }
    if (!md.log) md.log = (char *)"";
    md.created = (long)time(NULL);

    /* the temporary name is made exclusively: whatever holds it (the leftover of a killed
     * process of the same pid, a FIFO, a symbolic link) is removed first, never written
     * through or opened */
    if (unlink(tmp) != 0 && errno != ENOENT) {
        fail(&c, RH_EIO, "cannot remove the old '%.200s' (%s)", tmp, strerror(errno));
        return c.rc;
    }
    hid_t fapl = rh_h5__fapl(H5F_LIBVER_V18);
    hid_t f = fapl >= 0 ? H5Fcreate(tmp, H5F_ACC_EXCL, H5P_DEFAULT, fapl) : H5I_INVALID_HID;
    int err = errno;
    if (fapl >= 0) H5Pclose(fapl);
    if (f < 0) {
        fail(&c, RH_EIO, "cannot create '%.200s' (%s)", tmp, strerror(err));
        return c.rc;
    }
    if (rh_h5__attr_str(f, "format", RH_CKPT_FORMAT) < 0) fail(&c, RH_EIO, "root attributes");
    ck_scalar(&c, f, "format_version", 'i', &version);
    c.h = 0xcbf29ce484222325ULL; /* the header is checked on its own, not hashed */

    rh_params p = s->p;
    ck_params(&c, f, &p, version);
    ck_state(&c, f, (rh_sim *)s, version); /* CK_SAVE only reads through the pointer */
    void *blob = NULL;
    size_t blen = 0;
    ck_measure(&c, f, m, &blob, &blen);
    free(blob);
    ck_meta(&c, f, &md, version);

    uint64_t sum = c.h;
    if (c.rc == 0) {
        hid_t sp = H5Screate(H5S_SCALAR);
        hid_t a = sp >= 0 ? H5Acreate2(f, "checksum", H5T_STD_U64LE, sp, H5P_DEFAULT, H5P_DEFAULT)
                          : H5I_INVALID_HID;
        if (a < 0 || H5Awrite(a, H5T_NATIVE_UINT64, &sum) < 0)
            fail(&c, RH_EIO, "checksum not written");
        if (a >= 0) H5Aclose(a);
        if (sp >= 0) H5Sclose(sp);
        if (rh_h5__attr_str(f, "checksum_algorithm", "fnv1a64") < 0)
            fail(&c, RH_EIO, "checksum not written");
    }
    if (H5Fclose(f) < 0) fail(&c, RH_EIO, "closing the file failed (disk full?)");
    if (c.rc == 0 && fsync_path(tmp, 0) != 0) fail(&c, RH_EIO, "fsync: %s", strerror(errno));
    if (c.rc == 0 && rename(tmp, path) != 0)
        fail(&c, RH_EIO, "rename onto it: %s", strerror(errno));
    if (c.rc < 0) {
        unlink(tmp);
        return c.rc;
    }
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    if (fsync_path(dirname(dir), 1) != 0) {
        /* the file is complete and in place; only its durability across a power cut is in
         * doubt.  Report it: the caller may save again. */
        fail(&c, RH_EIO, "saved, but the directory could not be synced: %s", strerror(errno));
        return c.rc;
    }
    return 0;
}

/* Saving and the first reading run in a child process (isolate.h). */
typedef struct {
    const rh_sim *s;
    rh_meas *m;
    const char *path;
    const rh_ckpt_meta *meta;
    int version;
} job;

static int save_job(void *arg, char *why, size_t whylen)
{
    const job *j = arg;
    return save_format(j->s, j->m, j->path, j->meta, j->version, why, whylen);
}

static int save_isolated(const rh_sim *s, const rh_meas *m, const char *path,
                         const rh_ckpt_meta *meta, int version, char *why, size_t whylen)
{
    if (!rh_sim_prepared(s)) {
        snprintf(why, whylen, "no prepared sample to save");
        return RH_ESTATE;
    }
    job j = {s, (rh_meas *)m, path, meta, version};
    char what[300];
    snprintf(what, sizeof what, "cannot write checkpoint '%.200s'", path);
    return rh_isolated(save_job, &j, 0, what, why, whylen);
}

int rh_checkpoint_save(const rh_sim *s, const rh_meas *m, const char *path,
                       const rh_ckpt_meta *meta, char *why, size_t whylen)
{
    return save_isolated(s, m, path, meta, RH_CKPT_VERSION, why, whylen);
}

int rh_checkpoint__save_format(const rh_sim *s, const rh_meas *m, const char *path,
                               const rh_ckpt_meta *meta, int format_version, char *why,
                               size_t whylen)
{
    if (format_version < 1 || format_version > RH_CKPT_VERSION) {
        snprintf(why, whylen, "format_version %d: this build writes 1 to %d", format_version,
                 RH_CKPT_VERSION);
        return RH_ERANGE;
    }
    return save_isolated(s, m, path, meta, format_version, why, whylen);
}

int rh_checkpoint__load_here(rh_sim **out, rh_meas *m, const char *path, rh_ckpt_meta *meta_out,
                             char *why, size_t whylen)
{
    rh_h5__quiet();
    ck c = {CK_LOAD, 0, 0xcbf29ce484222325ULL, path, "/", why, whylen};
    /* what the name is, looked at without blocking: HDF5 opens it by name and a FIFO (no
     * writer) would block that open; a file swapped in between is the datadir.h caveat */
    struct stat st;
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (fd < 0 || fstat(fd, &st) != 0) {
        snprintf(why, whylen, "cannot open '%.200s': %s", path, strerror(errno));
        if (fd >= 0) close(fd);
        return RH_EIO;
    }
    close(fd);
    if (S_ISDIR(st.st_mode)) {
        fail(&c, RH_EIO, "it is a directory");
        return c.rc;
    }
    if (!S_ISREG(st.st_mode)) {
        fail(&c, RH_EIO, "not a regular file (a FIFO, socket or device)");
        return c.rc;
    }
    if (st.st_size == 0) {
        fail(&c, RH_EIO, "the file is empty");
        return c.rc;
    }
    if (H5Fis_hdf5(path) <= 0) {
        fail(&c, RH_EIO, "not an HDF5 file");
        return c.rc;
    }
    hid_t fapl = rh_h5__fapl(H5F_LIBVER_EARLIEST);
    hid_t f = fapl >= 0 ? H5Fopen(path, H5F_ACC_RDONLY, fapl) : H5I_INVALID_HID;
    if (fapl >= 0) H5Pclose(fapl);
    if (f < 0) {
        fail(&c, RH_EIO, "HDF5 cannot open it (truncated or damaged)");
        return c.rc;
    }
    char format[64];
    int version = 0;
    if (root_attr_str(f, "format", format, sizeof format) < 0) {
        fail(&c, RH_EIO, "an HDF5 file, but not a rheod checkpoint (no 'format' attribute)");
    } else if (strcmp(format, RH_CKPT_FORMAT) != 0) {
        fail(&c, RH_EIO, "an HDF5 file of another format ('%.40s')", format);
    } else if (root_attr_int(f, "format_version", &version) < 0) {
        fail(&c, RH_EIO, "no readable format_version");
    } else if (version > RH_CKPT_VERSION) {
        fail(&c, RH_EIO,
             "written by a newer rheod (checkpoint format %d; this build reads up to %d)", version,
             RH_CKPT_VERSION);
    } else if (version < 1) {
        fail(&c, RH_EIO, "format_version %d invalid", version);
    }

    rh_params p;
    rh_params_default(&p);
    ck_params(&c, f, &p, version);
    rh_sim *s = NULL;
    if (c.rc == 0) {
        char w[160];
        int rc = rh_sim_new(&s, &p, w, sizeof w);
        if (rc == RH_ENOMEM)
            fail(&c, RH_ENOMEM, "%s", w);
        else if (rc < 0)
            fail(&c, RH_EIO, "stored parameters refused: %s", w);
    }
    if (s) ck_state(&c, f, s, version);
    void *blob = NULL;
    size_t blen = 0;
    ck_measure(&c, f, NULL, &blob, &blen);
    rh_ckpt_meta md;
    memset(&md, 0, sizeof md);
    ck_meta(&c, f, &md, version);
    uint64_t want = c.h, stored = 0;
    if (c.rc == 0) {
        hid_t a = H5Aopen(f, "checksum", H5P_DEFAULT);
        if (a < 0 || H5Aread(a, H5T_NATIVE_UINT64, &stored) < 0)
            fail(&c, RH_EIO, "no readable checksum");
        else if (stored != want)
            fail(&c, RH_EIO, "checksum mismatch (stored %016llx, content %016llx): corrupted",
                 (unsigned long long)stored, (unsigned long long)want);
        if (a >= 0) H5Aclose(a);
    }
    if (H5Fclose(f) < 0) fail(&c, RH_EIO, "closing failed");
    if (s) validate(&c, s); /* after the checksum: damage is reported as such */
    validate_switch(&c, &md);
    if (c.rc == 0 && m) {
        int rc = blob ? rh_meas_blob_load(m, blob, blen) : 0;
        if (rc < 0)
            fail(&c, RH_EIO, "the statistics block is of another version or size");
        else if (!blob)
            rh_meas_reset(m, s);
    }
    free(blob);
    if (c.rc < 0) {
        rh_sim_free(s);
        rh_ckpt_meta_free(&md);
        return c.rc;
    }
    *out = s;
    if (meta_out)
        *meta_out = md;
    else
        rh_ckpt_meta_free(&md);
    return 0;
}

static int load_job(void *arg, char *why, size_t whylen)
{
    const job *j = arg;
    rh_sim *s = NULL;
    rh_ckpt_meta md;
    int rc = rh_checkpoint__load_here(&s, j->m, j->path, &md, why, whylen);
    if (rc == 0) {
        rh_sim_free(s);
        rh_ckpt_meta_free(&md);
    }
    return rc;
}

int rh_checkpoint_load(rh_sim **out, rh_meas *m, const char *path, rh_ckpt_meta *meta_out,
                       char *why, size_t whylen)
{
    /* read it all once in a child: only a file that loads there is read here, so a damaged
     * one never reaches this process's HDF5.  A minute, and a second per 10 MB, is far more
     * than a good file takes */
    struct stat st;
    double timeout = 60.0 + (stat(path, &st) == 0 ? (double)st.st_size / 1e7 : 0.0);
    job j = {NULL, m, path, NULL, 0};
    char what[300];
    snprintf(what, sizeof what, "'%.200s' is not a usable checkpoint", path);
    int rc = rh_isolated(load_job, &j, timeout, what, why, whylen);
    if (rc < 0) return rc;
    return rh_checkpoint__load_here(out, m, path, meta_out, why, whylen);
}
