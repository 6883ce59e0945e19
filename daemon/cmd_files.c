/* Commands that read and write files in the data directory: H5MD recordings, checkpoints,
 * LAMMPS data files (docs/files.md).
 *
 *   record start FILE [every=K] [what=stress,energy,positions,velocities,contacts|all]
 *   record stop
 *   save FILE            checkpoint of the sample, its statistics, the switching detector
 *                        and the session's log
 *   load FILE            a new sample from a checkpoint; on failure the running one stays
 *   export-lammps FILE [input=FILE2]   the configuration as a LAMMPS data file (and an
 *                        input script that runs rheod's model on it)
 *   import-lammps FILE   a configuration from a LAMMPS data file (N and the shear offset
 *                        from the file)
 *
 * Every FILE goes through rh_datadir_resolve first (err forbidden ... when the name breaks
 * the rules).  The recorder and the session's command log live here, one per process (the
 * engine is one per process): the engine reaches them through the rhd_files_* hooks, all
 * on the simulation thread, which also makes every HDF5 call. */
#define _XOPEN_SOURCE 700 /* nftw */
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <uv.h>

#include "checkpoint.h"
#include "commands.h"
#include "datadir.h"
#include "engine_hooks.h"
#include "error.h"
#include "h5md.h"
#include "lammps_data.h"
#include "log.h"

#define LOG_MAX ((size_t)64 << 20) /* bytes of command log kept for checkpoints */

/* The quota (--max-data-bytes): sizes estimated before a file is written, from what the
 * files take (docs/protocol.md, "Resource bounds"): a checkpoint about 180 bytes a disk
 * plus the command log and 128 KiB, a LAMMPS data file about 100 bytes a disk.  A
 * recording is measured while it grows, every QUOTA_CHECK_NS. */
#define CKPT_BYTES_PER_DISK 180
#define CKPT_BYTES_FIXED    (128 * 1024)
#define LMP_BYTES_PER_DISK  100
#define LMP_INPUT_BYTES     4096 /* the input script export-lammps input= writes */
#define REC_BYTES_START     (64 * 1024)
#define QUOTA_CHECK_NS      (500 * 1000 * 1000ULL)

static struct {
    rh_h5md *rec;
    char rec_name[RH_DATADIR_NAME_MAX + 1]; /* the client's name for it */
    char rec_path[4096];                    /* and where it is */
    long long rec_others;                   /* bytes of the data directory besides it */
    long long rec_size0, rec_size;          /* its size when opened, and at the last check */
    double rec_bps0;                        /* bytes a sample, guessed before the first flush */
    uint64_t rec_checked;                   /* uv_hrtime() of the last quota check */
    char *log;                              /* the session's commands, LF-terminated */
    size_t len, cap;
    int log_full;
} files;

/* ---- helpers ---- */

static int resolve(rhd_call *c, const char *name, char *path, size_t len)
{
    return rh_datadir_resolve(c->e->cfg->data_dir, name, path, len, c->why, sizeof c->why);
}

/* The core's messages name the resolved path; the client knows its own name, and the data
 * directory's location is none of its business.  The core quotes a path as %.200s: a
 * longer one appears cut short, and is the client's name all the same (rhd_engine_send
 * takes out whatever of the data directory is left).  Returns rc. */
#define CORE_QUOTE 200
static int unpath(rhd_call *c, int rc, const char *path, const char *name)
{
    char out[sizeof c->why];
    size_t plen = strlen(path), o = 0;
    for (const char *p = c->why; *p && o + 1 < sizeof out;) {
        size_t m = 0;
        while (m < plen && p[m] == path[m])
            m++;
        if (m == plen || m >= CORE_QUOTE) {
            o += (size_t)snprintf(out + o, sizeof out - o, "%s", name);
            if (o >= sizeof out) o = sizeof out - 1;
            p += m;
        } else {
            out[o++] = *p++;
        }
    }
    out[o] = '\0';
    memcpy(c->why, out, o + 1);
    return rc;
}

/* ---- the quota ---- */

static long long usage_sum;
static const char *usage_skip;

static int usage_add(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)ftw;
    if (flag == FTW_F && S_ISREG(st->st_mode) && !(usage_skip && strcmp(path, usage_skip) == 0))
        usage_sum += (long long)st->st_size;
    return 0;
}

/* Bytes of the regular files below the data directory (skip: a path not to count). */
static long long data_usage(const rhd_engine *e, const char *skip)
{
    usage_sum = 0;
    usage_skip = skip;
    nftw(e->cfg->data_dir, usage_add, 16, FTW_PHYS);
    usage_skip = NULL;
    return usage_sum;
}

/* RH_EQUOTA with why set when writing about `need` more bytes would take the data directory
 * past --max-data-bytes. */
static int quota_check(rhd_call *c, long long need, const char *what)
{
    long long max = c->e->cfg->max_data_bytes;
    if (max <= 0) return 0;
    long long used = data_usage(c->e, NULL);
    if (used + need <= max) return 0;
    snprintf(c->why, sizeof c->why,
             "%s needs about %lld bytes, the data directory holds %lld of its %lld "
             "(rheod --max-data-bytes): remove files or raise the limit",
             what, need, used, max);
    return RH_EQUOTA;
}

/* Ends the recording; `cause` goes into `event record-stopped` (NULL: no event). */
static int stop_recording(rhd_engine *e, const char *cause, char *why, size_t whylen, long *in_file)
{
    if (!files.rec) return 0;
    long samples = 0; /* in the file: after a failed write, fewer than were kept */
    char w[512] = "";
    int rc = rh_h5md_close_counted(files.rec, &samples, w, sizeof w);
    files.rec = NULL;
    rhd_log("recording %.200s stopped (%.200s): %ld samples%s%.300s", files.rec_name,
            cause ? cause : "record stop", samples, rc ? ": " : "", w);
    if (cause) {
        char buf[1024], reason[600];
        proto_out o;
        proto_out_init_fixed(&o, buf, sizeof buf);
        rhd_as_value(reason, sizeof reason, rc ? w : cause);
        proto_event_begin(&o, "record-stopped");
        proto_kv_str(&o, "file", files.rec_name);
        proto_kv_long(&o, "samples", samples);
        proto_kv_long(&o, "step", rhd_engine_step(e));
        proto_kv_str(&o, "reason", reason);
        proto_end(&o);
        rhd_engine_broadcast(e, &o);
    }
    if (rc < 0 && why) snprintf(why, whylen, "%s", w);
    if (in_file) *in_file = samples;
    return rc;
}

/* "state=ready prog=ramp paused=0 fresh=0": the daemon's words saved with a checkpoint. */
static void state_words(const rhd_engine *e, char *buf, size_t len)
{
    const rh_prog *g = rh_sim_prog(e->sim);
    snprintf(buf, len, "state=%s prog=%s paused=%d fresh=%d", rhd_state_name(rhd_engine_state(e)),
             !e->prog_active           ? "idle"
             : g->kind == RH_PROG_RAMP ? "ramp"
                                       : "run",
             e->paused, e->fresh);
}

/* ---- hooks for the engine ---- */

void rhd_files_command(rhd_engine *e, const char *line, size_t len)
{
    (void)e;
    if (files.log_full) return;
    if (files.len + len + 1 > LOG_MAX) {
        files.log_full = 1;
        rhd_log("the session's command log passed %zu bytes: later commands are not kept", LOG_MAX);
        return;
    }
    if (files.len + len + 2 > files.cap) {
        size_t cap = files.cap ? files.cap : 4096;
        while (cap < files.len + len + 2)
            cap *= 2;
        char *p = realloc(files.log, cap);
        if (!p) return;
        files.log = p;
        files.cap = cap;
    }
    char *dst = files.log + files.len;
    for (size_t i = 0; i < len; i++) {
        unsigned char ch = (unsigned char)line[i];
        dst[i] = ch >= 0x20 && ch <= 0x7e ? (char)ch : '?';
    }
    dst[len] = '\n';
    files.len += len + 1;
    files.log[files.len] = '\0';
    if (files.rec) {
        char one[PROTO_MAX_LINE + 1];
        size_t n = len < PROTO_MAX_LINE ? len : PROTO_MAX_LINE;
        memcpy(one, dst, n);
        one[n] = '\0';
        rh_h5md_log(files.rec, one);
    }
}

/* Under a quota the recording is flushed in small batches (the recorder would hold up to
 * 64 MiB of samples, or a second's): whenever the samples it holds would take about a
 * quarter of the room left (at most 1 MiB), by the bytes a sample has taken so far.  After
 * a flush, every QUOTA_CHECK_NS and when the daemon idles the file is measured; past the
 * quota the recording stops (the file keeps what it holds). */
static int rec_over_quota(rhd_engine *e, int now)
{
    long long max = e->cfg->max_data_bytes;
    if (max <= 0 || !files.rec) return 0;
    long written = rh_h5md_written(files.rec), pending = rh_h5md_samples(files.rec) - written;
    double bps = written > 0 && files.rec_size > files.rec_size0
                     ? (double)(files.rec_size - files.rec_size0) / (double)written
                     : files.rec_bps0;
    double room = (double)(max - files.rec_others - files.rec_size);
    double flush_at = room / 4 < 1048576.0 ? room / 4 : 1048576.0;
    if (flush_at < 4096) flush_at = 4096;
    int flush = pending > 0 && (double)pending * bps >= flush_at;
    uint64_t t = uv_hrtime();
    if (!now && !flush && t - files.rec_checked < QUOTA_CHECK_NS) return 0;
    files.rec_checked = t;
    if (flush && rh_h5md_flush(files.rec) < 0) return 0; /* the caller sees the error */
    struct stat st;
    long long size = stat(files.rec_path, &st) == 0 ? (long long)st.st_size : 0;
    files.rec_size = size;
    if (files.rec_others + size <= max) return 0;
    char cause[300];
    snprintf(cause, sizeof cause,
             "the data directory reached its quota of %lld bytes (rheod --max-data-bytes): "
             "recording stopped",
             max);
    stop_recording(e, cause, NULL, 0, NULL);
    return 1;
}

void rhd_files_after_step(rhd_engine *e)
{
    if (!files.rec) return;
    if (rh_h5md_append(files.rec, e->sim) < 0) {
        char cause[300];
        snprintf(cause, sizeof cause, "%s", rh_h5md_error(files.rec));
        stop_recording(e, cause, NULL, 0, NULL);
        return;
    }
    if (rec_over_quota(e, 0) == 0 && files.rec && rh_h5md_error(files.rec)[0]) {
        char cause[300];
        snprintf(cause, sizeof cause, "%s", rh_h5md_error(files.rec));
        stop_recording(e, cause, NULL, 0, NULL);
    }
}

void rhd_files_idle(rhd_engine *e)
{
    if (files.rec && rh_h5md_flush(files.rec) < 0) {
        char cause[300];
        snprintf(cause, sizeof cause, "%s", rh_h5md_error(files.rec));
        stop_recording(e, cause, NULL, 0, NULL);
        return;
    }
    rec_over_quota(e, 1);
}

void rhd_files_shutdown(rhd_engine *e)
{
    stop_recording(e, "shutdown", NULL, 0, NULL);
    free(files.log);
    files.log = NULL;
    files.len = files.cap = 0;
}

int rhd_files_status(const rhd_engine *e, proto_out *o)
{
    (void)e;
    proto_kv_str(o, "record", files.rec ? files.rec_name : "none");
    return proto_kv_long(o, "record_samples", files.rec ? rh_h5md_samples(files.rec) : 0);
}

/* ---- record ---- */

static int record_start(rhd_call *c)
{
    rhd_engine *e = c->e;
    if (c->req->argc != 2) {
        snprintf(c->why, sizeof c->why, "usage: record start FILE [every=K] [what=LIST]");
        return RH_EINVAL;
    }
    if (files.rec) {
        snprintf(c->why, sizeof c->why, "already recording to %.200s: record stop first",
                 files.rec_name);
        return RH_EBUSY;
    }
    if (!rh_sim_prepared(e->sim)) {
        snprintf(c->why, sizeof c->why, "no sample: run `prepare` first");
        return RH_ESTATE;
    }
    rh_h5md_opts o;
    rh_h5md_opts_default(&o);
    o.author = e->cfg ? e->cfg->author : NULL;
    int rc = rhd_key_count(c, "every", 1, 1e12, &o.every, NULL);
    if (rc < 0) return rc;
    const char *what = proto_get(c->req, "what");
    if (what && (rc = rh_h5md_parse_what(what, &o.what, c->why, sizeof c->why)) < 0) return rc;
    const char *name = c->req->argv[1];
    char path[4096];
    if ((rc = resolve(c, name, path, sizeof path)) < 0) return rc;
    if ((rc = quota_check(c, REC_BYTES_START, "a recording")) < 0) return rc;
    if ((rc = rh_h5md_open(&files.rec, path, e->sim, &o, c->why, sizeof c->why)) < 0) {
        files.rec = NULL;
        return unpath(c, rc, path, name);
    }
    snprintf(files.rec_name, sizeof files.rec_name, "%s", name);
    snprintf(files.rec_path, sizeof files.rec_path, "%s", path);
    files.rec_others = e->cfg->max_data_bytes > 0 ? data_usage(e, path) : 0;
    struct stat st;
    files.rec_size0 = files.rec_size = stat(path, &st) == 0 ? (long long)st.st_size : 0;
    /* positions and velocities 32 bytes a disk, contact counts 4, and the scalars */
    files.rec_bps0 = 512.0 + 40.0 * (double)rh_sim_params(e->sim)->n;
    files.rec_checked = uv_hrtime();
    /* the whole session so far, this command included */
    for (size_t at = 0; at < files.len;) {
        const char *nl = memchr(files.log + at, '\n', files.len - at);
        size_t n = nl ? (size_t)(nl - (files.log + at)) : files.len - at;
        char one[PROTO_MAX_LINE + 1];
        size_t k = n < PROTO_MAX_LINE ? n : PROTO_MAX_LINE;
        memcpy(one, files.log + at, k);
        one[k] = '\0';
        rh_h5md_log(files.rec, one);
        at += n + 1;
    }
    char words[96];
    rhd_log(
        "recording to %s every %ld steps (%s)", name, o.every,
        rh_h5md_what_names(o.what ? o.what : RH_REC_STRESS | RH_REC_ENERGY, words, sizeof words));
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "file", name);
    proto_kv_long(c->out, "every", o.every);
    proto_kv_str(c->out, "what", words);
    return rhd_ok_end(c);
}

int rhd_cmd_record(rhd_call *c)
{
    const char *sub = c->req->argv[0];
    if (strcmp(sub, "start") == 0) return record_start(c);
    if (strcmp(sub, "stop") != 0 || c->req->argc != 1 || c->req->nkv != 0) {
        snprintf(c->why, sizeof c->why,
                 "usage: record start FILE [every=K] [what=LIST] | record stop");
        return RH_EINVAL;
    }
    if (!files.rec) {
        snprintf(c->why, sizeof c->why, "not recording");
        return RH_ESTATE;
    }
    char name[sizeof files.rec_name];
    snprintf(name, sizeof name, "%s", files.rec_name);
    long samples = 0;
    int rc = stop_recording(c->e, NULL, c->why, sizeof c->why, &samples);
    if (rc < 0) return rc; /* the file keeps what was written before the error */
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "file", name);
    proto_kv_long(c->out, "samples", samples);
    return rhd_ok_end(c);
}

/* ---- checkpoints ---- */

int rhd_cmd_save(rhd_call *c)
{
    rhd_engine *e = c->e;
    const char *name = c->req->argv[0];
    char path[4096];
    int rc = resolve(c, name, path, sizeof path);
    if (rc < 0) return rc;
    long long need = (long long)CKPT_BYTES_PER_DISK * rh_sim_params(e->sim)->n +
                     (long long)files.len + CKPT_BYTES_FIXED;
    if ((rc = quota_check(c, need, "the checkpoint")) < 0) return rc;
    rh_ckpt_meta meta;
    memset(&meta, 0, sizeof meta);
    state_words(e, meta.state, sizeof meta.state);
    meta.log = files.log;
    meta.have_switch = 1; /* as it is, off included: load brings back exactly this */
    meta.sw = e->sw;
    if ((rc = rh_checkpoint_save(e->sim, e->meas, path, &meta, c->why, sizeof c->why)) < 0)
        return unpath(c, rc, path, name);
    rhd_log("saved checkpoint %s at step %ld", name, rhd_engine_step(e));
    if (files.rec) files.rec_others = data_usage(e, files.rec_path);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "file", name);
    return rhd_ok_end(c);
}

static int word_flag(const char *words, const char *key)
{
    const char *p = strstr(words, key);
    return p && p[strlen(key)] == '1';
}

int rhd_cmd_load(rhd_call *c)
{
    rhd_engine *e = c->e;
    const char *name = c->req->argv[0];
    char path[4096];
    int rc = resolve(c, name, path, sizeof path);
    if (rc < 0) return rc;
    /* the new sample is built completely first: on failure nothing here has changed */
    rh_sim *fresh = NULL;
    rh_ckpt_meta meta;
    memset(&meta, 0, sizeof meta);
    rc = rh_checkpoint_load(&fresh, e->meas, path, &meta, c->why, sizeof c->why);
    if (rc < 0) return unpath(c, rc, path, name);

    /* the old sample goes: its programme ends, a recording of it stops */
    rhd_engine_prog_end(e, "load");
    int recording = files.rec != NULL;
    stop_recording(e, "load", NULL, 0, NULL);
    /* the detector as saved (none: off); a programme in progress comes back paused */
    rhd_engine_loaded(e, fresh, word_flag(meta.state, "fresh="),
                      meta.have_switch ? &meta.sw : NULL);
    rhd_log("loaded checkpoint %s (rheod %s, step %ld, %s)", name, meta.version, rhd_engine_step(e),
            meta.state);

    rh_view v;
    rh_sim_view(e->sim, &v);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "file", name);
    proto_kv_str(c->out, "state", rhd_state_name(rhd_engine_state(e)));
    proto_kv_long(c->out, "n", v.n);
    proto_kv_double(c->out, "gdot", v.gdot);
    proto_kv_double(c->out, "strain", rhd_engine_strain(e));
    proto_kv_str(c->out, "version", meta.version[0] ? meta.version : "?");
    proto_kv_long(c->out, "record_stopped", recording);
    rh_ckpt_meta_free(&meta);
    return rhd_ok_end(c);
}

/* ---- LAMMPS ---- */

/* The name of the file at `to` as seen from the folder of the file at `from` (both
 * resolved paths below the data directory): "../" for each folder of from's not shared,
 * then the rest of to.  0, or -1 when it does not fit. */
static int relative_name(const char *from, const char *to, char *out, size_t len)
{
    size_t common = 0; /* length of the shared folders, up to and with a '/' */
    for (size_t i = 0; from[i] && from[i] == to[i]; i++)
        if (from[i] == '/') common = i + 1;
    size_t o = 0;
    for (const char *p = from + common; *p; p++)
        if (*p == '/') {
            if (o + 3 >= len) return -1;
            memcpy(out + o, "../", 3);
            o += 3;
        }
    int m = snprintf(out + o, len - o, "%s", to + common);
    return m < 0 || (size_t)m >= len - o ? -1 : 0;
}

int rhd_cmd_export_lammps(rhd_call *c)
{
    const char *name = c->req->argv[0];
    const char *input = proto_get(c->req, "input");
    char path[4096], ipath[4096];
    int rc = resolve(c, name, path, sizeof path);
    if (rc < 0) return rc;
    if (input) {
        if ((rc = resolve(c, input, ipath, sizeof ipath)) < 0) return rc;
        if (strcmp(ipath, path) == 0) {
            snprintf(c->why, sizeof c->why, "input=%.200s names the data file itself", input);
            return RH_EINVAL;
        }
    }
    long long need = (long long)LMP_BYTES_PER_DISK * rh_sim_params(c->e->sim)->n + 4096;
    if (input) need += LMP_INPUT_BYTES;
    if ((rc = quota_check(c, need, input ? "the data file and its input" : "the data file")) < 0)
        return rc;
    /* the input's name for the data file checked before anything is written; the data file
     * first, then the input (a failed input leaves the data file, never an input without it) */
    char differs[128] = "", rel[4096];
    if (input) {
        if (relative_name(ipath, path, rel, sizeof rel) < 0) {
            snprintf(c->why, sizeof c->why, "name too long");
            return RH_EINVAL;
        }
        if ((rc = rh_lammps_input_name_ok(rel, c->why, sizeof c->why)) < 0) return rc;
    }
    if ((rc = rh_lammps_write(c->e->sim, path, c->why, sizeof c->why)) < 0)
        return unpath(c, rc, path, name);
    if (input && (rc = rh_lammps_write_input(c->e->sim, ipath, rel, differs, sizeof differs, c->why,
                                             sizeof c->why)) < 0)
        return unpath(c, rc, ipath, input);
    if (files.rec) files.rec_others = data_usage(c->e, files.rec_path);
    /* the tangential springs do not fit a data file: said in the reply, every time */
    long springs = rh_lammps_springs(c->e->sim);
    rh_view v;
    rh_sim_view(c->e->sim, &v);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "file", name);
    if (input) proto_kv_str(c->out, "input", input);
    proto_kv_double(c->out, "offset", v.offset);
    proto_kv_str(c->out, "springs", springs > 0 ? "dropped" : "none");
    proto_kv_long(c->out, "nsprings", springs);
    if (input) proto_kv_str(c->out, "lammps_differs", differs[0] ? differs : "none");
    return rhd_ok_end(c);
}

int rhd_cmd_import_lammps(rhd_call *c)
{
    rhd_engine *e = c->e;
    const char *name = c->req->argv[0];
    char path[4096];
    int rc = resolve(c, name, path, sizeof path);
    if (rc < 0) return rc;
    /* N comes from the file: a sample of another size is made for it (the parameters and
     * the rate carried over, as set-n does) and replaces the running one only when the
     * whole file was taken; a set-n before is overridden */
    long natoms = 0;
    if ((rc = rh_lammps_atoms(path, &natoms, c->why, sizeof c->why)) < 0)
        return unpath(c, rc, path, name);
    const long n_before = rh_sim_params(e->sim)->n;
    int resized = natoms != n_before;
    if (resized) {
        if ((rc = rhd_check_max_n(c, natoms)) < 0) return rc;
        rh_params np = *rh_sim_params(e->sim);
        np.n = natoms;
        if ((rc = rh_params_check(&np, c->why, sizeof c->why)) < 0) return rc;
        rh_sim *fresh = NULL;
        if ((rc = rh_sim_new(&fresh, &np, c->why, sizeof c->why)) < 0) return rc;
        rh_view ov;
        rh_sim_view(e->sim, &ov);
        char why[128];
        rh_sim_set_rate(fresh, ov.gdot, why, sizeof why);
        if ((rc = rh_lammps_read(fresh, path, c->why, sizeof c->why)) < 0) {
            rh_sim_free(fresh);
            return unpath(c, rc, path, name);
        }
        rhd_engine_replace_sim(e, fresh); /* the daemon's threads set on it there */
    } else if ((rc = rh_lammps_read(e->sim, path, c->why, sizeof c->why)) < 0) {
        return unpath(c, rc, path, name);
    }
    /* a new configuration at step 0: like prepare */
    int recording = files.rec != NULL;
    stop_recording(e, "import-lammps", NULL, 0, NULL);
    int stopped = rhd_engine_changed(e, "import-lammps", 1);
    rh_view v;
    rh_sim_view(e->sim, &v);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "file", name);
    proto_kv_long(c->out, "n", v.n);
    proto_kv_double(c->out, "L", v.L);
    proto_kv_double(c->out, "phi", rh_sim_params(e->sim)->phi);
    proto_kv_double(c->out, "offset", v.offset);
    proto_kv_double(c->out, "gdot", v.gdot);
    proto_kv_long(c->out, "n_before", n_before);
    proto_kv_long(c->out, "stopped", stopped);
    proto_kv_long(c->out, "record_stopped", recording);
    return rhd_ok_end(c);
}
