#include "streams.h"

#include <math.h>
#include <string.h>

/* data stress step= time= strain= gdot= sxy= p= n1= */
static int fmt_stress(const rhd_engine *e, proto_out *o)
{
    const rh_obs *ob = rh_sim_obs(e->sim);
    proto_data_begin(o, "stress");
    proto_kv_long(o, "step", ob->step);
    proto_kv_double(o, "time", ob->time);
    proto_kv_double(o, "strain", ob->strain);
    proto_kv_double(o, "gdot", ob->gdot);
    proto_kv_double(o, "sxy", ob->sxy);
    proto_kv_double(o, "p", ob->p);
    proto_kv_double(o, "n1", ob->n1);
    return proto_end(o);
}

/* data energy step= time= strain= ekin= erot= eel= etot= power= diss_drag= diss_dashpot=
 * diss_fric= */
static int fmt_energy(const rhd_engine *e, proto_out *o)
{
    const rh_obs *ob = rh_sim_obs(e->sim);
    proto_data_begin(o, "energy");
    proto_kv_long(o, "step", ob->step);
    proto_kv_double(o, "time", ob->time);
    proto_kv_double(o, "strain", ob->strain);
    proto_kv_double(o, "ekin", ob->ekin);
    proto_kv_double(o, "erot", ob->erot);
    proto_kv_double(o, "eel", ob->eel);
    proto_kv_double(o, "etot", ob->etot);
    proto_kv_double(o, "power", ob->power);
    proto_kv_double(o, "diss_drag", ob->diss_drag);
    proto_kv_double(o, "diss_dashpot", ob->diss_dashpot);
    proto_kv_double(o, "diss_fric", ob->diss_fric);
    return proto_end(o);
}

/* data control step= time= strain= gdot= sxy= target= sxy_f= pstrain= ptime= motor=
 * (cmd_stress.c's programmes: the target and the motor's filtered stress under stress
 * control, nan otherwise; pstrain and ptime since the programme began: a creep curve) */
static int fmt_control(const rhd_engine *e, proto_out *o)
{
    const rh_obs *ob = rh_sim_obs(e->sim);
    const rh_prog *g = rh_sim_prog(e->sim);
    int stress = g->kind == RH_PROG_STRESS || g->kind == RH_PROG_STRESS_RAMP;
    int prog = g->kind != RH_PROG_IDLE;
    proto_data_begin(o, "control");
    proto_kv_long(o, "step", ob->step);
    proto_kv_double(o, "time", ob->time);
    proto_kv_double(o, "strain", ob->strain);
    proto_kv_double(o, "gdot", ob->gdot);
    proto_kv_double(o, "sxy", ob->sxy);
    proto_kv_double(o, "target", stress ? g->ctrl.target : NAN);
    proto_kv_double(o, "sxy_f", stress ? g->ctrl.sigma_f : NAN);
    proto_kv_double(o, "pstrain", prog ? ob->strain - g->start_strain : NAN);
    proto_kv_double(o, "ptime", prog ? ob->time - g->start_time : NAN);
    proto_kv_str(o, "motor", stress ? rh_motor_name(g->ctrl.motor) : "none");
    return proto_end(o);
}

static const rhd_stream table[] = {
    {"stress", fmt_stress},
    {"energy", fmt_energy},
    {"control", fmt_control},
    {NULL, NULL},
};

_Static_assert(sizeof table / sizeof *table - 1 <= RHD_MAX_STREAMS, "too many streams");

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
