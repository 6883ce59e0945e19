#include "streams.h"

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

static const rhd_stream table[] = {
    {"stress", fmt_stress},
    {"energy", fmt_energy},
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
