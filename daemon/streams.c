#include "streams.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "control.h"
#include "log.h"

/* data stress step= time= strain= gdot= sxy= p= n1= */
enum { S_STEP, S_TIME, S_STRAIN, S_GDOT, S_SXY, S_P, S_N1 };

static void take_stress(const rhd_engine *e, double *v)
{
    const rh_obs *ob = rh_sim_obs(e->sim);
    v[S_STEP] = (double)ob->step, v[S_TIME] = ob->time, v[S_STRAIN] = ob->strain;
    v[S_GDOT] = ob->gdot, v[S_SXY] = ob->sxy, v[S_P] = ob->p, v[S_N1] = ob->n1;
}

/* the three keys every stream starts with */
static void put_where(const double *v, proto_out *o)
{
    proto_kv_long(o, "step", (long)v[0]); /* steps < 2^53: exact in a double */
    proto_kv_double(o, "time", v[1]);
    proto_kv_double(o, "strain", v[2]);
}

static int fmt_stress(const double *v, proto_out *o)
{
    proto_data_begin(o, "stress");
    put_where(v, o);
    proto_kv_double(o, "gdot", v[S_GDOT]);
    proto_kv_double(o, "sxy", v[S_SXY]);
    proto_kv_double(o, "p", v[S_P]);
    proto_kv_double(o, "n1", v[S_N1]);
    return proto_end(o);
}

/* data energy step= time= strain= ekin= erot= eel= etot= power= diss_drag= diss_dashpot=
 * diss_fric= */
static const char *const energy_keys[] = {"ekin",  "erot",      "eel",          "etot",
                                          "power", "diss_drag", "diss_dashpot", "diss_fric"};

static void take_energy(const rhd_engine *e, double *v)
{
    const rh_obs *ob = rh_sim_obs(e->sim);
    v[0] = (double)ob->step, v[1] = ob->time, v[2] = ob->strain;
    const double x[] = {ob->ekin,  ob->erot,      ob->eel,          ob->etot,
                        ob->power, ob->diss_drag, ob->diss_dashpot, ob->diss_fric};
    memcpy(v + 3, x, sizeof x);
}

static int fmt_energy(const double *v, proto_out *o)
{
    proto_data_begin(o, "energy");
    put_where(v, o);
    for (size_t k = 0; k < sizeof energy_keys / sizeof *energy_keys; k++)
        proto_kv_double(o, energy_keys[k], v[3 + k]);
    return proto_end(o);
}

/* data control step= time= strain= gdot= sxy= target= sxy_f= pstrain= ptime= motor=
 * (cmd_stress.c's programmes: the target and the motor's filtered stress under stress
 * control, nan otherwise; pstrain and ptime since the programme began: a creep curve) */
enum { C_GDOT = 3, C_SXY, C_TARGET, C_SXYF, C_PSTRAIN, C_PTIME, C_MOTOR };

static void take_control(const rhd_engine *e, double *v)
{
    const rh_obs *ob = rh_sim_obs(e->sim);
    const rh_prog *g = rh_sim_prog(e->sim);
    int stress = g->kind == RH_PROG_STRESS || g->kind == RH_PROG_STRESS_RAMP;
    int prog = g->kind != RH_PROG_IDLE;
    v[0] = (double)ob->step, v[1] = ob->time, v[2] = ob->strain;
    v[C_GDOT] = ob->gdot, v[C_SXY] = ob->sxy;
    v[C_TARGET] = stress ? g->ctrl.target : NAN;
    v[C_SXYF] = stress ? g->ctrl.sigma_f : NAN;
    v[C_PSTRAIN] = prog ? ob->strain - g->start_strain : NAN;
    v[C_PTIME] = prog ? ob->time - g->start_time : NAN;
    v[C_MOTOR] = stress ? (double)g->ctrl.motor : -1.0; /* -1: none */
}

static int fmt_control(const double *v, proto_out *o)
{
    proto_data_begin(o, "control");
    put_where(v, o);
    proto_kv_double(o, "gdot", v[C_GDOT]);
    proto_kv_double(o, "sxy", v[C_SXY]);
    proto_kv_double(o, "target", v[C_TARGET]);
    proto_kv_double(o, "sxy_f", v[C_SXYF]);
    proto_kv_double(o, "pstrain", v[C_PSTRAIN]);
    proto_kv_double(o, "ptime", v[C_PTIME]);
    proto_kv_str(o, "motor", v[C_MOTOR] < 0 ? "none" : rh_motor_name((int)v[C_MOTOR]));
    return proto_end(o);
}

static const rhd_stream table[] = {
    {"stress", take_stress, fmt_stress},
    {"energy", take_energy, fmt_energy},
    {"control", take_control, fmt_control},
    {NULL, NULL, NULL},
};

_Static_assert(sizeof table / sizeof *table - 1 <= RHD_MAX_STREAMS, "too many streams");
_Static_assert(3 + sizeof energy_keys / sizeof *energy_keys <= RHD_REC_VALS, "energy record");
_Static_assert(C_MOTOR < RHD_REC_VALS, "control record");

const rhd_stream *rhd_streams(void)
{
    return table;
}

int rhd_stream_find(const char *name)
{
    for (int i = 0; table[i].name; i++)
        if (strcmp(table[i].name, name) == 0) return i;
    return -1;
}

rhd_blob *rhd_streams_render(rhd_blob *b)
{
    const long n = b->nrec;
    proto_out o;
    proto_out_init(&o);
    for (long i = 0; i < n && !o.overflow; i++) {
        rhd_rec r; /* the text bytes carry no alignment */
        memcpy(&r, b->text + (size_t)i * sizeof r, sizeof r);
        if (r.stream >= 0 && r.stream < (int)(sizeof table / sizeof *table) - 1)
            table[r.stream].format(r.v, &o);
    }
    rhd_blob *t = o.overflow ? NULL : rhd_blob_new(b->client, RHD_OUT_RECORD, o.buf, o.len);
    if (t) {
        t->nrec = n;
        t->dropped = b->dropped;
    } else {
        rhd_log("out of memory: %ld data records for client %llu are lost", n,
                (unsigned long long)b->client);
    }
    proto_out_free(&o);
    free(b);
    return t;
}
