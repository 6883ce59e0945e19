/* Commands that read and write files in the data directory: H5MD recordings, checkpoints,
 * LAMMPS data files (docs/files.md).
 *
 *   record start FILE [every=K] [what=stress,energy,positions,velocities,contacts|all]
 *   record stop
 *   save FILE            checkpoint of the sample, its statistics, the switching detector
 *                        and the session's log
 *   load FILE            a new sample from a checkpoint; on failure the running one stays
 *   export-lammps FILE   the configuration as a LAMMPS data file
 *   import-lammps FILE   a configuration from a LAMMPS data file (same N)
 *
 * Every FILE goes through rh_datadir_resolve first (err forbidden ... when the name breaks
 * the rules).  The recorder and the session's command log live here, one per process (the
 * engine is one per process): the engine reaches them through the rhd_files_* hooks, all
 * on the simulation thread, which also makes every HDF5 call. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "checkpoint.h"
#include "commands.h"
#include "datadir.h"
#include "error.h"
#include "h5md.h"
#include "lammps_data.h"
#include "log.h"

#define LOG_MAX ((size_t)64 << 20) /* bytes of command log kept for checkpoints */

static struct {
    rh_h5md *rec;
    char rec_name[RH_DATADIR_NAME_MAX + 1]; /* the client's name for it */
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
 * directory's location is none of its business.  Returns rc. */
static int unpath(rhd_call *c, int rc, const char *path, const char *name)
{
    char out[sizeof c->why];
    size_t plen = strlen(path), o = 0;
    for (const char *p = c->why; *p && o + 1 < sizeof out;) {
        if (strncmp(p, path, plen) == 0) {
            o += (size_t)snprintf(out + o, sizeof out - o, "%s", name);
            if (o >= sizeof out) o = sizeof out - 1;
            p += plen;
        } else {
            out[o++] = *p++;
        }
    }
    out[o] = '\0';
    memcpy(c->why, out, o + 1);
    return rc;
}

/* Ends the recording; `cause` goes into `event record-stopped` (NULL: no event). */
static int stop_recording(rhd_engine *e, const char *cause, char *why, size_t whylen)
{
    if (!files.rec) return 0;
    long samples = rh_h5md_samples(files.rec);
    char w[512] = "";
    int rc = rh_h5md_close(files.rec, w, sizeof w);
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

void rhd_files_after_step(rhd_engine *e)
{
    if (!files.rec) return;
    if (rh_h5md_append(files.rec, e->sim) < 0) {
        char cause[300];
        snprintf(cause, sizeof cause, "%s", rh_h5md_error(files.rec));
        stop_recording(e, cause, NULL, 0);
    }
}

void rhd_files_idle(rhd_engine *e)
{
    if (files.rec && rh_h5md_flush(files.rec) < 0) {
        char cause[300];
        snprintf(cause, sizeof cause, "%s", rh_h5md_error(files.rec));
        stop_recording(e, cause, NULL, 0);
    }
}

void rhd_files_shutdown(rhd_engine *e)
{
    stop_recording(e, "shutdown", NULL, 0);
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

static const char *what_words(unsigned what, char *buf, size_t len)
{
    static const char *names[] = {"stress", "energy", "positions", "velocities", "contacts"};
    buf[0] = '\0';
    for (int i = 0; i < 5; i++)
        if (what & (1u << i)) {
            if (buf[0]) strncat(buf, ",", len - strlen(buf) - 1);
            strncat(buf, names[i], len - strlen(buf) - 1);
        }
    return buf;
}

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
    int rc = rhd_key_count(c, "every", 1, 1e12, &o.every, NULL);
    if (rc < 0) return rc;
    const char *what = proto_get(c->req, "what");
    if (what && (rc = rh_h5md_parse_what(what, &o.what, c->why, sizeof c->why)) < 0) return rc;
    const char *name = c->req->argv[1];
    char path[4096];
    if ((rc = resolve(c, name, path, sizeof path)) < 0) return rc;
    if ((rc = rh_h5md_open(&files.rec, path, e->sim, &o, c->why, sizeof c->why)) < 0) {
        files.rec = NULL;
        return unpath(c, rc, path, name);
    }
    snprintf(files.rec_name, sizeof files.rec_name, "%s", name);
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
    rhd_log("recording to %s every %ld steps (%s)", name, o.every,
            what_words(o.what ? o.what : RH_REC_STRESS | RH_REC_ENERGY, words, sizeof words));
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
    long samples = rh_h5md_samples(files.rec);
    int rc = stop_recording(c->e, NULL, c->why, sizeof c->why);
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
    rh_ckpt_meta meta;
    memset(&meta, 0, sizeof meta);
    state_words(e, meta.state, sizeof meta.state);
    meta.log = files.log;
    meta.have_switch = 1; /* as it is, off included: load brings back exactly this */
    meta.sw = e->sw;
    if ((rc = rh_checkpoint_save(e->sim, e->meas, path, &meta, c->why, sizeof c->why)) < 0)
        return unpath(c, rc, path, name);
    rhd_log("saved checkpoint %s at step %ld", name, rhd_engine_step(e));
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
    stop_recording(e, "load", NULL, 0);
    e->threads = rh_sim_set_threads(fresh, e->cfg->threads);
    rh_sim_free(e->sim);
    e->sim = fresh;
    e->unstable = 0;
    e->trouble[0] = '\0';
    e->fresh = word_flag(meta.state, "fresh=");
    /* the detector as saved; a checkpoint without one (format 1) turns it off: thresholds
     * and dwells of the sample that was running here say nothing about the loaded one */
    if (meta.have_switch)
        e->sw = meta.sw;
    else
        memset(&e->sw, 0, sizeof e->sw);
    rh_stress_report sr;
    rh_meas_stress(e->meas, e->sim, &sr);
    e->stats_strain0 = sr.strain_start;
    /* a programme in progress comes back paused: `resume` continues it where it was */
    e->prog_active = rh_sim_prog(e->sim)->kind != RH_PROG_IDLE;
    e->paused = e->prog_active;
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

int rhd_cmd_export_lammps(rhd_call *c)
{
    const char *name = c->req->argv[0];
    char path[4096];
    int rc = resolve(c, name, path, sizeof path);
    if (rc < 0) return rc;
    if ((rc = rh_lammps_write(c->e->sim, path, c->why, sizeof c->why)) < 0)
        return unpath(c, rc, path, name);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "file", name);
    return rhd_ok_end(c);
}

int rhd_cmd_import_lammps(rhd_call *c)
{
    rhd_engine *e = c->e;
    const char *name = c->req->argv[0];
    char path[4096];
    int rc = resolve(c, name, path, sizeof path);
    if (rc < 0) return rc;
    if ((rc = rh_lammps_read(e->sim, path, c->why, sizeof c->why)) < 0)
        return unpath(c, rc, path, name);
    /* a new configuration at step 0: like prepare */
    int recording = files.rec != NULL;
    stop_recording(e, "import-lammps", NULL, 0);
    int stopped = rhd_engine_changed(e, "import-lammps", 1);
    rh_view v;
    rh_sim_view(e->sim, &v);
    proto_ok_begin(c->out);
    proto_kv_str(c->out, "file", name);
    proto_kv_long(c->out, "n", v.n);
    proto_kv_double(c->out, "L", v.L);
    proto_kv_double(c->out, "phi", rh_sim_params(e->sim)->phi);
    proto_kv_long(c->out, "stopped", stopped);
    proto_kv_long(c->out, "record_stopped", recording);
    return rhd_ok_end(c);
}
