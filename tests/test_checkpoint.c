/* Checkpoints: a run of 2K steps equals K steps, save, load into a fresh sample, K steps,
 * bit for bit (positions, velocities, springs, stress, statistics), for both veval modes,
 * with a shear-rate ramp in progress and neighbour-list rebuilds in both halves.  The
 * daemon's switching detector comes back bit for bit and continues identically; a file
 * without one (also format 1) loads without.  Then every kind of bad file is refused with
 * RH_EIO and leaves the caller's objects alone. */
#include <hdf5.h>

#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "checkpoint.h"
#include "error.h"
#include "measure.h"
#include "state.h"
#include "test_sample.h"
#include "testutil.h"

#define N 300
#define K 1500

static char dir[512];

/* Under LeakSanitizer: HDF5 1.10.8 leaks the object header it was decoding when a damaged
 * file's metadata fails its checksum (H5O_protect's error path, seen with
 * H5set_free_list_limits(0, ...) and fast_unwind_on_malloc=0), which the damaged copies
 * below provoke on purpose.  Its free lists recycle blocks, so the reported allocation site
 * is arbitrary: allocations made inside libhdf5 are not counted; ours still are.  The load
 * closes every identifier it opens (H5Fget_obj_count was 1 before every H5Fclose). */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libhdf5\n";
}

static void pathof(char *out, size_t len, const char *name)
{
    snprintf(out, len, "%s/%s", dir, name);
}

static int nthreads = 1;

static rh_sim *make(int veval)
{
    rh_params p;
    rh_params_default(&p);
    p.n = N;
    p.phi = 0.8;
    p.veval = veval;
    p.seed = 7;
    p.skin = 0.04; /* a thin skin: rebuilds every few hundred steps even at gdot ~ 1e-3 */
    char why[256];
    rh_sim *s = ts_make_p(&p, why, sizeof why);
    if (!s || rh_sim_set_rate(s, 1e-3, why, sizeof why) < 0) {
        printf("cannot make a sample: %s\n", why);
        exit(1);
    }
    rh_sim_set_threads(s, nthreads);
    /* a logarithmic ramp 1e-3 -> 5e-3 over a strain of 0.08: under way at K and at 2K */
    rh_prog g = {0};
    g.kind = RH_PROG_RAMP;
    g.until = RH_UNTIL_STRAIN;
    g.amount = 0.08;
    g.from = 1e-3;
    g.to = 5e-3;
    g.logramp = 1;
    if (rh_sim_prog_start(s, &g, why, sizeof why) < 0) {
        printf("cannot start the ramp: %s\n", why);
        exit(1);
    }
    return s;
}

static int run(rh_sim *s, rh_meas *m, int steps)
{
    for (int i = 0; i < steps; i++) {
        int rc = rh_sim_prog_step(s);
        if (rc < 0) {
            printf("step failed: %s\n", rh_sim_trouble(s));
            return rc;
        }
        rh_meas_update(m, s);
    }
    return 0;
}

#define SAME(a, b, cnt) (memcmp((a), (b), (size_t)(cnt) * sizeof *(a)) == 0)

/* Every persistent field of the two samples, bit for bit; names the first difference. */
static const char *diff_state(const rh_sim *a, const rh_sim *b)
{
    for (const rh_param_desc *d = rh_params_table(); d->name; d++) {
        char va[64], vb[64];
        rh_params_get(&a->p, d, va, sizeof va);
        rh_params_get(&b->p, d, vb, sizeof vb);
        if (strcmp(va, vb) != 0) return d->name;
    }
    if (a->n != b->n || a->prepared != b->prepared) return "n/prepared";
    if (!SAME(&a->L, &b->L, 1) || !SAME(&a->offset, &b->offset, 1) || !SAME(&a->gdot, &b->gdot, 1))
        return "L/offset/gdot";
    if (a->step != b->step || !SAME(&a->time, &b->time, 1) || !SAME(&a->time_c, &b->time_c, 1) ||
        !SAME(&a->strain, &b->strain, 1) || !SAME(&a->strain_c, &b->strain_c, 1))
        return "step/time/strain";
    long n = a->n;
    if (!SAME(a->x, b->x, n) || !SAME(a->y, b->y, n)) return "positions";
    if (!SAME(a->vx, b->vx, n) || !SAME(a->vy, b->vy, n) || !SAME(a->w, b->w, n))
        return "velocities";
    if (!SAME(a->fx, b->fx, n) || !SAME(a->fy, b->fy, n) || !SAME(a->tq, b->tq, n)) return "forces";
    if (!SAME(a->ax, b->ax, n) || !SAME(a->ay, b->ay, n)) return "ax/ay";
    if (!SAME(a->rad, b->rad, n) || !SAME(a->mass, b->mass, n) || !SAME(a->minv, b->minv, n) ||
        !SAME(a->iinv, b->iinv, n))
        return "radii/masses";
    if (!SAME(a->tag, b->tag, n)) return "tags";
    const rh_nlist *p = &a->nl, *q = &b->nl;
    if (p->npairs != q->npairs || p->nbuild != q->nbuild || !SAME(&p->rlist, &q->rlist, 1) ||
        !SAME(&p->strain_since, &q->strain_since, 1) || !SAME(&p->dmax2, &q->dmax2, 1))
        return "nlist bookkeeping";
    if (!SAME(p->start, q->start, n + 1) || !SAME(p->nbr, q->nbr, p->npairs)) return "nlist";
    if (!p->hx != !q->hx) return "springs present";
    if (p->hx && (!SAME(p->hx, q->hx, p->npairs) || !SAME(p->hy, q->hy, p->npairs)))
        return "springs";
    const rh_prog *g = &a->prog, *h = &b->prog;
    if (g->kind != h->kind || g->until != h->until || g->start_step != h->start_step ||
        g->logramp != h->logramp || !SAME(&g->amount, &h->amount, 1) ||
        !SAME(&g->start_strain, &h->start_strain, 1) || !SAME(&g->start_time, &h->start_time, 1) ||
        !SAME(&g->from, &h->from, 1) || !SAME(&g->to, &h->to, 1))
        return "programme";
    if (memcmp(&a->obs, &b->obs, sizeof a->obs) != 0) return "obs";
    return NULL;
}

static int same_meas(const rh_meas *a, const rh_meas *b)
{
    size_t la = rh_meas_blob_size(a), lb = rh_meas_blob_size(b);
    if (la != lb) return 0;
    unsigned char *ba = malloc(la), *bb = malloc(lb);
    int ok = ba && bb && rh_meas_blob_save(a, ba, la) == 0 && rh_meas_blob_save(b, bb, lb) == 0 &&
             memcmp(ba, bb, la) == 0;
    free(ba);
    free(bb);
    return ok;
}

static int no_tmp_left(void)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int clean = 1;
    while (d && (e = readdir(d)))
        if (strstr(e->d_name, ".tmp.")) clean = 0;
    if (d) closedir(d);
    return clean;
}

static void restart_case(int veval, const char *label)
{
    char path[600], why[512];
    snprintf(path, sizeof path, "%s/restart-%s.h5", dir, label);
    rh_meas *ma, *mb, *mc;
    rh_meas_new(&ma, 0);
    rh_meas_new(&mb, 0);
    rh_meas_new(&mc, 0);

    rh_sim *a = make(veval);
    rh_meas_reset(ma, a);
    long b0 = rh_sim_rebuilds(a);
    int ok = run(a, ma, K) == 0;
    long b1 = rh_sim_rebuilds(a);
    ok = ok && run(a, ma, K) == 0;
    long b2 = rh_sim_rebuilds(a);
    CHECK(ok, "[%s] 2K=%d steps run", label, 2 * K);
    CHECK(b1 > b0 && b2 > b1, "[%s] neighbour-list rebuilds in both halves (%ld, %ld)", label,
          b1 - b0, b2 - b1);
    CHECK(a->prog.kind == RH_PROG_RAMP,
          "[%s] the ramp is still in progress after 2K steps "
          "(%.0f%% done, rate %.4g)",
          label, 100 * rh_sim_prog_done(a), a->gdot);

    rh_sim *b = make(veval);
    rh_meas_reset(mb, b);
    run(b, mb, K);
    CHECK(b->prog.kind == RH_PROG_RAMP && rh_sim_prog_done(b) > 0.05,
          "[%s] the ramp is part done at the save (%.0f%%)", label, 100 * rh_sim_prog_done(b));

    /* a long command log */
    size_t loglen = 200000;
    char *log = malloc(loglen + 1);
    for (size_t i = 0; i < loglen; i++)
        log[i] = i % 61 == 60 ? '\n' : (char)('a' + i % 26);
    log[loglen] = '\0';
    rh_ckpt_meta meta = {0};
    snprintf(meta.state, sizeof meta.state, "running rate=%g record=off", b->gdot);
    meta.log = log;
    int rc = rh_checkpoint_save(b, mb, path, &meta, why, sizeof why);
    CHECK(rc == 0, "[%s] save at step %ld: %s", label, b->step, rc ? why : "ok");
    CHECK(no_tmp_left(), "[%s] no temporary file left after the save", label);

    rh_sim *c = NULL;
    rh_ckpt_meta got = {0};
    rc = rh_checkpoint_load(&c, mc, path, &got, why, sizeof why);
    CHECK(rc == 0 && c, "[%s] load into a fresh sample: %s", label, rc ? why : "ok");
    if (!c) exit(1);
    rh_sim_set_threads(c, nthreads); /* not part of a checkpoint: the daemon sets its own */
    const char *d = diff_state(b, c);
    CHECK(!d, "[%s] loaded state equals the saved one bit for bit%s%s", label, d ? ": " : "",
          d ? d : "");
    CHECK(same_meas(mb, mc), "[%s] statistics restored", label);
    CHECK(strcmp(got.version, RHEOD_VERSION) == 0 && strcmp(got.state, meta.state) == 0 &&
              got.log && strcmp(got.log, log) == 0 && got.created > 0,
          "[%s] metadata restored (version %s, state '%s', log of %zu bytes)", label, got.version,
          got.state, got.log ? strlen(got.log) : 0);
    rh_ckpt_meta_free(&got);

    long c0 = rh_sim_rebuilds(c);
    ok = run(c, mc, K) == 0;
    CHECK(ok, "[%s] K more steps after the load", label);
    run(b, mb, K);
    long n = a->n;
    CHECK(rh_sim_rebuilds(c) - c0 == b2 - b1 && c->nl.nbuild == a->nl.nbuild,
          "[%s] same rebuilds after the restart (%ld)", label, rh_sim_rebuilds(c) - c0);
    CHECK(SAME(a->x, c->x, n) && SAME(a->y, c->y, n) && SAME(a->tag, c->tag, n),
          "[%s] positions bitwise identical (memcmp) to the uninterrupted run", label);
    CHECK(SAME(a->vx, c->vx, n) && SAME(a->vy, c->vy, n) && SAME(a->w, c->w, n),
          "[%s] velocities bitwise identical", label);
    CHECK(a->nl.npairs == c->nl.npairs && SAME(a->nl.hx, c->nl.hx, a->nl.npairs) &&
              SAME(a->nl.hy, c->nl.hy, a->nl.npairs),
          "[%s] tangential springs bitwise identical (%ld pairs, %ld contacts)", label,
          a->nl.npairs, a->obs.ncontact);
    CHECK(memcmp(rh_sim_obs(a), rh_sim_obs(c), sizeof(rh_obs)) == 0,
          "[%s] stress and all observables bitwise identical (sxy=%.17g)", label,
          rh_sim_obs(c)->sxy);
    CHECK(same_meas(ma, mc), "[%s] statistics bitwise identical", label);
    d = diff_state(a, c);
    CHECK(!d, "[%s] whole persistent state identical%s%s", label, d ? ": " : "", d ? d : "");
    d = diff_state(a, b);
    CHECK(!d, "[%s] (control: the saved sample continued in memory equals it too)", label);

    rh_sim_free(a);
    rh_sim_free(b);
    rh_sim_free(c);
    rh_meas_free(ma);
    rh_meas_free(mb);
    rh_meas_free(mc);
    free(log);
}

/* ---- the switching detector ---- */

/* A signal that crosses both thresholds every 40 samples or so, with noise that recrosses
 * one now and then (the state must not follow it). */
static long feed_signal(rh_switch *w, long from, long count)
{
    long switches = 0;
    for (long i = from; i < from + count; i++) {
        unsigned long r = (unsigned long)i * 2654435761UL % 1000;
        double v = sin(2 * M_PI * (double)i / 83.0) + 0.3 * ((double)r / 1000.0 - 0.5);
        switches +=
            rh_switch_feed(w, 1000 + i, 1e-3 * (double)(1000 + i), 0.01 * (double)(1000 + i), v);
    }
    return switches;
}

static void switch_case(void)
{
    char path[600], why[512];
    pathof(path, sizeof path, "switch.h5");
    rh_sim *s = make(RH_VEVAL_PREDICT);
    rh_ckpt_meta meta = {0};
    snprintf(meta.state, sizeof meta.state, "state=ready");
    /* on the rate: var = 1 and solid below, so that no field of the fed detector is 0 */
    CHECK(rh_switch_init(&meta.sw, RH_SW_RATE, -0.5, 0.5, 3) == 0, "switch detector armed");
    long n1 = feed_signal(&meta.sw, 0, 400);
    meta.have_switch = 1;
    /* no padding: 33 eight-byte words (checkpoint.c asserts the size), so memcmp compares
     * every field, and a field the file left out would load as 0 */
    uint64_t words[sizeof(rh_switch) / 8];
    memcpy(words, &meta.sw, sizeof words);
    int zero = -1;
    for (size_t i = 0; i < sizeof words / sizeof *words; i++)
        if (words[i] == 0 && zero < 0) zero = (int)i;
    CHECK(n1 >= 6 && meta.sw.dwell[0].count > 0 && meta.sw.dwell[1].count > 0 && zero < 0,
          "400 samples: %ld switches, dwells %ld fluid / %ld solid, no zero word (first: %d)", n1,
          meta.sw.dwell[0].count, meta.sw.dwell[1].count, zero);
    int rc = rh_checkpoint_save(s, NULL, path, &meta, why, sizeof why);
    CHECK(rc == 0, "save with the switch detector: %s", rc ? why : "ok");
    rh_sim *c = NULL;
    rh_ckpt_meta got = {0};
    rc = rh_checkpoint_load(&c, NULL, path, &got, why, sizeof why);
    CHECK(rc == 0 && got.have_switch == 1 && memcmp(&got.sw, &meta.sw, sizeof got.sw) == 0,
          "the detector loads bit for bit (have_switch=%d, %ld switches, state %s): %s",
          got.have_switch, got.sw.switches, rh_switch_state_name(got.sw.state), rc ? why : "ok");
    long na = feed_signal(&meta.sw, 400, 300), nb = feed_signal(&got.sw, 400, 300);
    CHECK(na > 0 && na == nb && memcmp(&got.sw, &meta.sw, sizeof got.sw) == 0,
          "fed 300 more samples, both detectors switch alike (%ld) and stay bitwise equal", na);
    rh_ckpt_meta_free(&got);
    rh_sim_free(c);
    c = NULL;

    /* a damaged detector, with a valid checksum, is refused: feed indexes with the state */
    rh_ckpt_meta forged = meta;
    forged.sw.state = 2;
    rh_checkpoint_save(s, NULL, path, &forged, why, sizeof why);
    rc = rh_checkpoint_load(&c, NULL, path, NULL, why, sizeof why);
    CHECK(rc == RH_EIO && !c && strstr(why, "meta/switch/state=2"),
          "refused a forged detector state: %s", why);
    forged = meta;
    forged.sw.smooth = 0;
    rh_checkpoint_save(s, NULL, path, &forged, why, sizeof why);
    rc = rh_checkpoint_load(&c, NULL, path, NULL, why, sizeof why);
    CHECK(rc == RH_EIO && !c, "refused forged detector thresholds: %s", why);

    /* without one: saved so, and format 1, which never had one */
    meta.have_switch = 0;
    rc = rh_checkpoint_save(s, NULL, path, &meta, why, sizeof why);
    memset(&got, 0, sizeof got);
    got.have_switch = 1;
    int rc2 = rh_checkpoint_load(&c, NULL, path, &got, why, sizeof why);
    rh_switch none;
    memset(&none, 0, sizeof none);
    CHECK(rc == 0 && rc2 == 0 && got.have_switch == 0 && memcmp(&got.sw, &none, sizeof none) == 0,
          "a checkpoint saved without the detector loads with have_switch=0: %s", rc2 ? why : "ok");
    rh_ckpt_meta_free(&got);
    rh_sim_free(c);
    c = NULL;
    meta.have_switch = 1;
    rc = rh_checkpoint__save_format(s, NULL, path, &meta, 1, why, sizeof why);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    int fv = 0;
    hid_t a = f >= 0 ? H5Aopen(f, "format_version", H5P_DEFAULT) : -1;
    if (a >= 0) {
        H5Aread(a, H5T_NATIVE_INT, &fv);
        H5Aclose(a);
    }
    int has = f >= 0 ? H5Lexists(f, "meta/switch", H5P_DEFAULT) : -1;
    if (f >= 0) H5Fclose(f);
    CHECK(rc == 0 && fv == 1 && has == 0, "a format-1 file: format_version=%d, meta/switch %s", fv,
          has == 0 ? "absent" : "present");
    memset(&got, 0, sizeof got);
    got.have_switch = 1;
    rc = rh_checkpoint_load(&c, NULL, path, &got, why, sizeof why);
    const char *d = rc ? why : c ? diff_state(s, c) : "nothing";
    CHECK(rc == 0 && got.have_switch == 0 && !d && strcmp(got.state, meta.state) == 0,
          "a format-1 file loads, the same sample, have_switch=0: %s", d ? d : "ok");
    rh_ckpt_meta_free(&got);
    rh_sim_free(c);
    rc = rh_checkpoint__save_format(s, NULL, path, &meta, RH_CKPT_VERSION + 1, why, sizeof why);
    CHECK(rc == RH_ERANGE, "no file of a format this build does not know is written: %s", why);
    rh_sim_free(s);
}

/* ---- bad files ---- */

static unsigned char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    *len = 0;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc((size_t)n);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    *len = (size_t)n;
    return b;
}

static void spit(const char *path, const void *b, size_t len)
{
    FILE *f = fopen(path, "wb");
    if (!f) return;
    if (len) fwrite(b, 1, len, f);
    fclose(f);
}

static rh_sim *sentinel_sim;
static rh_meas *victim_meas, *victim_copy;

/* Load must fail with RH_EIO and leave *s, m and meta as they were.  Returns 1 if so. */
static int refused_quiet(const char *path, char *why, size_t whylen)
{
    rh_sim *s = sentinel_sim;
    rh_ckpt_meta meta = {0};
    snprintf(meta.state, sizeof meta.state, "untouched");
    int rc = rh_checkpoint_load(&s, victim_meas, path, &meta, why, whylen);
    return rc == RH_EIO && s == sentinel_sim && same_meas(victim_meas, victim_copy) &&
           strcmp(meta.state, "untouched") == 0 && meta.log == NULL && why[0];
}

static void refused(const char *label, const char *path)
{
    char why[512] = "";
    CHECK(refused_quiet(path, why, sizeof why), "refused %s: %s", label, why);
}

/* Loads path; 1 when it fails cleanly, 0 when it loads a state equal to ref, -1 when it
 * loads something else (the corruption went unnoticed). */
static int refused_or_same(const char *path, const rh_sim *ref, char *why, size_t whylen)
{
    rh_sim *s = sentinel_sim;
    rh_meas *m;
    rh_meas_new(&m, 0);
    int rc = rh_checkpoint_load(&s, m, path, NULL, why, whylen);
    int r;
    if (rc == RH_EIO && s == sentinel_sim)
        r = 1;
    else if (rc == 0 && !diff_state(s, ref))
        r = 0;
    else
        r = -1;
    if (rc == 0) rh_sim_free(s);
    rh_meas_free(m);
    return r;
}

static haddr_t data_offset(const char *path, const char *dset)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = f >= 0 ? H5Dopen2(f, dset, H5P_DEFAULT) : -1;
    haddr_t off = d >= 0 ? H5Dget_offset(d) : HADDR_UNDEF;
    if (d >= 0) H5Dclose(d);
    if (f >= 0) H5Fclose(f);
    return off;
}

static void bad_files(void)
{
    char good[600], bad[600], why[512];
    pathof(good, sizeof good, "good.h5");
    pathof(bad, sizeof bad, "bad.h5");
    rh_sim *s = make(RH_VEVAL_PREDICT);
    rh_meas *m;
    rh_meas_new(&m, 0);
    rh_meas_reset(m, s);
    run(s, m, 300);
    int rc = rh_checkpoint_save(s, m, good, NULL, why, sizeof why);
    CHECK(rc == 0, "save a reference checkpoint: %s", rc ? why : "ok");
    rh_sim *ref = NULL;
    rc = rh_checkpoint_load(&ref, NULL, good, NULL, why, sizeof why);
    CHECK(rc == 0 && !diff_state(ref, s), "the reference loads (meas and meta NULL): %s",
          rc ? why : "ok");

    /* the caller's objects that every failed load must leave alone */
    sentinel_sim = s;
    rh_meas_new(&victim_meas, 0);
    rh_meas_new(&victim_copy, 0);
    rh_meas_reset(victim_meas, s);
    rh_meas_reset(victim_copy, s);
    for (int i = 0; i < 5; i++) {
        rh_meas_update(victim_meas, s);
        rh_meas_update(victim_copy, s);
    }

    size_t len = 0;
    unsigned char *img = slurp(good, &len);
    CHECK(img && len > 4096, "reference file read (%zu bytes)", len);
    if (!img) return;

    /* truncated at many lengths */
    const double cuts[] = {0.001, 0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99};
    int all = 1;
    char first[512] = "";
    for (size_t i = 0; i < sizeof cuts / sizeof *cuts; i++) {
        spit(bad, img, (size_t)(cuts[i] * (double)len));
        if (!refused_quiet(bad, why, sizeof why)) all = 0;
        if (i == 4) snprintf(first, sizeof first, "%s", why);
    }
    size_t tails[] = {len - 1, len - 8, 8, 96, 512};
    for (size_t i = 0; i < sizeof tails / sizeof *tails; i++) {
        spit(bad, img, tails[i]);
        if (!refused_quiet(bad, why, sizeof why)) all = 0;
    }
    CHECK(all, "refused truncated files (13 lengths, from 8 bytes to size-1), e.g.: %s", first);

    /* bytes changed inside the raw data of positions and springs: only the checksum sees it */
    const char *targets[] = {"state/x",   "state/vy",  "nlist/hx",
                             "nlist/nbr", "state/tag", "measure/blob"};
    for (size_t t = 0; t < sizeof targets / sizeof *targets; t++) {
        haddr_t off = data_offset(good, targets[t]);
        if (off == HADDR_UNDEF || off + 64 > len) {
            CHECK(0, "raw data of %s located", targets[t]);
            continue;
        }
        img[off + 43] ^= 0x10;
        spit(bad, img, len);
        img[off + 43] ^= 0x10;
        char w[512] = "";
        CHECK(refused_quiet(bad, w, sizeof w), "refused one bit flipped in %s: %s", targets[t], w);
    }

    /* bytes flipped anywhere: refused, or (a byte HDF5 never reads) loads the same state */
    int nref = 0, nsame = 0, nbad = 0;
    for (int i = 1; i <= 200; i++) {
        size_t off = (size_t)((double)len * i / 201.0);
        img[off] ^= 0xff;
        img[off + 1] ^= 0x5a;
        spit(bad, img, len);
        img[off] ^= 0xff;
        img[off + 1] ^= 0x5a;
        int r = refused_or_same(bad, ref, why, sizeof why);
        if (r > 0)
            nref++;
        else if (r == 0)
            nsame++;
        else {
            nbad++;
            printf("     undetected corruption at offset %zu\n", off);
        }
    }
    CHECK(nbad == 0,
          "200 damaged copies (2 bytes flipped, spread over the file): %d refused, "
          "%d harmless (unused bytes), %d undetected",
          nref, nsame, nbad);

    /* a foreign HDF5 file, one with a foreign format attribute, text, empty, a directory */
    hid_t f = H5Fcreate(bad, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t dims[1] = {4};
    double v[4] = {1, 2, 3, 4};
    hid_t sp = H5Screate_simple(1, dims, NULL);
    hid_t ds =
        H5Dcreate2(f, "something_else", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(ds);
    H5Sclose(sp);
    H5Fclose(f);
    refused("a foreign HDF5 file", bad);

    f = H5Fcreate(bad, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t st = H5Tcopy(H5T_C_S1);
    H5Tset_size(st, 5);
    sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(f, "format", st, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, st, "h5md");
    H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(st);
    H5Fclose(f);
    refused("an HDF5 file of another format", bad);

    spit(bad, "step x y\n1 2 3\n", 15);
    refused("a text file", bad);
    spit(bad, "", 0);
    refused("an empty file", bad);
    char sub[600];
    pathof(sub, sizeof sub, "adir");
    mkdir(sub, 0700);
    refused("a directory", sub);
    pathof(sub, sizeof sub, "missing.h5");
    refused("a missing file", sub);

    /* a newer format version, a missing dataset, an unknown parameter */
    spit(bad, img, len);
    f = H5Fopen(bad, H5F_ACC_RDWR, H5P_DEFAULT);
    a = H5Aopen(f, "format_version", H5P_DEFAULT);
    int newer = RH_CKPT_VERSION + 1;
    H5Awrite(a, H5T_NATIVE_INT, &newer);
    H5Aclose(a);
    H5Fclose(f);
    refused("a newer format version", bad);
    spit(bad, img, len);
    f = H5Fopen(bad, H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(f, "state/vx", H5P_DEFAULT);
    H5Fclose(f);
    refused("a checkpoint without state/vx", bad);
    spit(bad, img, len);
    f = H5Fopen(bad, H5F_ACC_RDWR, H5P_DEFAULT);
    sp = H5Screate(H5S_SCALAR);
    ds = H5Dcreate2(f, "parameters/warp_drive", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT,
                    H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(ds);
    H5Sclose(sp);
    H5Fclose(f);
    refused("a checkpoint with a parameter this build does not know", bad);
    spit(bad, img, len);
    f = H5Fopen(bad, H5F_ACC_RDWR, H5P_DEFAULT);
    ds = H5Dopen2(f, "parameters/kn", H5P_DEFAULT);
    double kn = 2.0;
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &kn);
    H5Dclose(ds);
    H5Fclose(f);
    refused("a parameter changed after the save", bad);

    /* forged files: a valid checksum over an inconsistent state (written through save,
     * which stores whatever it is given); load must check what the simulator indexes with */
    struct {
        const char *what;
        int kind;
    } forgeries[] = {{"tags that are not a permutation", 0},
                     {"a partner slot out of range", 1},
                     {"neighbour offsets that decrease", 2},
                     {"an image offset outside [0, L)", 3},
                     {"a negative radius", 4},
                     {"a pair listed twice", 5},
                     {"a slot paired with itself", 6}};
    for (size_t k = 0; k < sizeof forgeries / sizeof *forgeries; k++) {
        rh_sim *fz = NULL;
        if (rh_checkpoint_load(&fz, NULL, good, NULL, why, sizeof why) < 0) break;
        switch (forgeries[k].kind) {
        case 0:
            fz->tag[3] = fz->tag[4];
            break;
        case 1:
            fz->nl.nbr[fz->nl.npairs / 2] = (int32_t)(fz->n + 7);
            break;
        case 2:
            fz->nl.start[fz->n / 2] = fz->nl.npairs + 100;
            break;
        case 3:
            fz->offset = fz->L * 1.5;
            break;
        case 4:
            fz->rad[7] = -0.5;
            break;
        default: { /* a slot with two partners: the second becomes the first's (5), or
                    * the slot itself (6) */
            long i = 0;
            while (i < fz->n && fz->nl.start[i + 1] - fz->nl.start[i] < 2)
                i++;
            if (i == fz->n) break;
            const long p0 = fz->nl.start[i];
            fz->nl.nbr[p0 + 1] = forgeries[k].kind == 5 ? fz->nl.nbr[p0] : (int32_t)i;
        }
        }
        rc = rh_checkpoint_save(fz, NULL, bad, NULL, why, sizeof why);
        rh_sim_free(fz);
        char w[512] = "";
        CHECK(rc == 0 && refused_quiet(bad, w, sizeof w), "refused a forged file with %s: %s",
              forgeries[k].what, w);
    }

    /* saving: into a missing directory, onto a directory; neither leaves anything */
    pathof(sub, sizeof sub, "nodir/x.h5");
    rc = rh_checkpoint_save(s, m, sub, NULL, why, sizeof why);
    CHECK(rc == RH_EIO, "save into a missing directory refused: %s", why);
    pathof(sub, sizeof sub, "adir");
    rc = rh_checkpoint_save(s, m, sub, NULL, why, sizeof why);
    struct stat sb;
    CHECK(rc == RH_EIO && stat(sub, &sb) == 0 && S_ISDIR(sb.st_mode),
          "save onto a directory refused, the directory stays: %s", why);
    CHECK(no_tmp_left(), "no temporary files left by failed saves");
    /* replacing a checkpoint */
    run(s, m, 10);
    rc = rh_checkpoint_save(s, m, good, NULL, why, sizeof why);
    rh_sim *again = NULL;
    int rc2 = rh_checkpoint_load(&again, NULL, good, NULL, why, sizeof why);
    CHECK(rc == 0 && rc2 == 0 && again->step == s->step && !diff_state(again, s),
          "a second save replaces the first (step %ld)", again ? again->step : -1L);
    rh_sim_free(again);
    rh_sim *unprepared;
    rh_params p;
    rh_params_default(&p);
    p.n = 50;
    rh_sim_new(&unprepared, &p, why, sizeof why);
    rc = rh_checkpoint_save(unprepared, NULL, good, NULL, why, sizeof why);
    CHECK(rc == RH_ESTATE, "an unprepared sample is not saved: %s", why);
    rh_sim_free(unprepared);

    free(img);
    rh_sim_free(ref);
    rh_sim_free(s);
    rh_meas_free(m);
    rh_meas_free(victim_meas);
    rh_meas_free(victim_copy);
}

static void restart_predict(void)
{
    restart_case(RH_VEVAL_PREDICT, "predict");
}

static void restart_half(void)
{
    restart_case(RH_VEVAL_HALF, "half");
}

static void restart_predict_2threads(void)
{
    rh_params pp;
    rh_params_default(&pp);
    pp.n = 10;
    rh_sim *probe;
    char why[128];
    if (rh_sim_new(&probe, &pp, why, sizeof why) == 0) {
        if (rh_sim_set_threads(probe, 2) == 2) { /* built with OpenMP, 2 cores */
            nthreads = 2;
            restart_case(RH_VEVAL_PREDICT, "predict-2threads");
            nthreads = 1;
        } else {
            printf("skip the 2-thread restart: no OpenMP or a single core\n");
        }
        rh_sim_free(probe);
    }
}

static const tu_case cases[] = {
    TU_CASE(restart_predict), TU_CASE(restart_half), TU_CASE(restart_predict_2threads),
    TU_CASE(switch_case),     TU_CASE(bad_files),    {0}};

int main(int argc, char **argv)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/rheod-ckpt-XXXXXX", tmp && *tmp ? tmp : "/tmp");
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
