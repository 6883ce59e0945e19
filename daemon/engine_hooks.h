/* The engine's hooks: how the simulation thread tells the command modules what a turn did,
 * without naming their functions.  Private to the engine and the modules that implement
 * hooks (cmd_drive.c, cmd_stress.c, cmd_files.c); the table itself is data in commands.c,
 * beside the command table, so that engine.c names no handler (tests/test_layering.sh).
 *
 * One entry per module, in the order the engine calls them; a NULL slot is skipped.  All
 * run on the simulation thread.  Adding a hook: a slot here, the call in engine.c, the
 * function in its module, and the module's entry in commands.c. */
#ifndef RHD_ENGINE_HOOKS_H
#define RHD_ENGINE_HOOKS_H

#include "engine.h"

typedef struct rhd_hook {
    const char *name; /* the module, for the reader */
    /* after every step that succeeded, before the data records of the step are taken */
    void (*after_step)(rhd_engine *e);
    /* the statistics were reset (rhd_engine_reset_stats) */
    void (*stats_reset)(rhd_engine *e);
    /* the engine is about to sleep until the inbox has something */
    void (*idle)(rhd_engine *e);
    /* the engine ends, before the pending waits are answered and `event shutdown` goes */
    void (*shutdown)(rhd_engine *e);
    /* The reply to a pending `wait` into o (a fixed buffer of 1 KiB): `ok finished=F ...`,
     * or `err unstable ...` when unstable.  Exactly one entry has it. */
    void (*wait_reply)(const rhd_engine *e, proto_out *o, int finished, int unstable);
} rhd_hook;

/* The table, terminated by an entry with name == NULL (commands.c). */
const rhd_hook *rhd_hooks(void);

/* ---- the hooks, by module ---- */

/* cmd_drive.c */
void rhd_drive_wait_reply(const rhd_engine *e, proto_out *o, int finished, int unstable);
/* cmd_stress.c: motor and switch events after each step; the detector's reset with the
 * statistics */
void rhd_stress_after_step(rhd_engine *e);
void rhd_stress_reset(rhd_engine *e);
/* cmd_files.c: the recorder (a sample after each step, flushed when idle, closed at the
 * end) and the session's command log */
void rhd_files_after_step(rhd_engine *e);
void rhd_files_idle(rhd_engine *e);
void rhd_files_shutdown(rhd_engine *e);

#endif
