/* LAMMPS data files: see lammps_data.h for the format and the rules. */
#include "lammps_data.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "error.h"
#include "state.h"

/* ------------------------------------------------------------------------------------ */
/* writing */

/* PATH.tmp.<pid>, as a checkpoint's: the daemon removes those of dead processes at start.
 * Made exclusively, whatever held the name removed first (never written through: a FIFO,
 * a symbolic link).  On success *tmp (malloc'd) and *f belong to the caller, who passes
 * them to close_tmp. */
static int open_tmp(const char *path, char **tmp_out, FILE **f_out, char *why, size_t whylen)
{
    size_t plen = strlen(path);
    char *tmp = malloc(plen + 32);
    if (!tmp) {
        snprintf(why, whylen, "out of memory");
        return RH_ENOMEM;
    }
    snprintf(tmp, plen + 32, "%s.tmp.%ld", path, (long)getpid());
    if (unlink(tmp) != 0 && errno != ENOENT) {
        snprintf(why, whylen, "cannot remove the old %.200s: %s", tmp, strerror(errno));
        free(tmp);
        return RH_EIO;
    }
    int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) {
        snprintf(why, whylen, "cannot create a temporary file beside %.200s: %s", path,
                 strerror(errno));
        free(tmp);
        return RH_EIO;
    }
    (void)fchmod(fd, 0644);
    FILE *f = fdopen(fd, "w");
    if (!f) {
        snprintf(why, whylen, "cannot open %.200s: %s", tmp, strerror(errno));
        close(fd);
        unlink(tmp);
        free(tmp);
        return RH_EIO;
    }
    *tmp_out = tmp, *f_out = f;
    return 0;
}

/* Flushes, syncs and closes f, then renames tmp over path; frees tmp.  0 or RH_EIO (the
 * temporary file removed). */
static int close_tmp(FILE *f, char *tmp, const char *path, char *why, size_t whylen)
{
    int bad = ferror(f) || fflush(f) != 0 || fsync(fileno(f)) != 0;
    int err = errno;
    if (fclose(f) != 0 && !bad) bad = 1, err = errno;
    if (!bad && rename(tmp, path) != 0) bad = 1, err = errno;
    if (bad) {
        snprintf(why, whylen, "cannot write %.200s: %s", path, strerror(err));
        unlink(tmp);
        free(tmp);
        return RH_EIO;
    }
    free(tmp);
    return 0;
}

int rh_lammps_write(const rh_sim *s, const char *path, char *why, size_t whylen)
{
    if (!rh_sim_prepared(s)) {
        snprintf(why, whylen, "no configuration to write: prepare the sample first");
        return RH_ESTATE;
    }
    const rh_params *p = rh_sim_params(s);
    rh_view v;
    rh_sim_view(s, &v);
    const long n = v.n;
    const double L = v.L;

    /* write in tag order when the tags are a permutation of 0..n-1 (they always are) */
    long *slot = malloc((size_t)(n > 0 ? n : 1) * sizeof *slot);
    if (!slot) {
        snprintf(why, whylen, "out of memory");
        return RH_ENOMEM;
    }
    for (long i = 0; i < n; i++)
        slot[i] = -1;
    int perm = 1;
    for (long i = 0; i < n && perm; i++) {
        long t = v.tag[i];
        if (t < 0 || t >= n || slot[t] >= 0)
            perm = 0;
        else
            slot[t] = i;
    }
    if (!perm)
        for (long i = 0; i < n; i++)
            slot[i] = i;

    char *tmp = NULL;
    FILE *f = NULL;
    int rc = open_tmp(path, &tmp, &f, why, whylen);
    if (rc < 0) {
        free(slot);
        return rc;
    }

    /* tilt: the offset in [-L/2, L/2), so LAMMPS sees the same images */
    const double xy = v.offset >= 0.5 * L ? v.offset - L : v.offset;
    const int disc = p->mass_model == RH_MASS_DISC;
    const rh_obs *o = rh_sim_obs(s);
    fprintf(f,
            "LAMMPS data file written by rheod (atom_style sphere, dimension 2): "
            "phi %.17g offset %.17g gdot %.17g strain %.17g step %ld mass %s\n\n",
            p->phi, v.offset, v.gdot, o->strain, o->step, disc ? "disc" : "sphere");
    fprintf(f, "%ld atoms\n2 atom types\n\n", n);
    fprintf(f, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n-0.5 0.5 zlo zhi\n%.17g 0 0 xy xz yz\n\n", L, L,
            xy);
    fprintf(f, "Atoms # sphere\n\n");
    const double rsplit = 0.5 * (p->r_small + p->r_large);
    for (long t = 0; t < n; t++) {
        long i = slot[t];
        double r = v.rad[i], x = v.x[i], y = v.y[i];
        /* the same point inside LAMMPS's parallelogram (no image flags needed) */
        double lx = x - xy * (y / L);
        if (lx < 0.0)
            x += L;
        else if (lx >= L)
            x -= L;
        /* mass / (4/3 pi r^3) */
        double dens = disc ? p->density * 0.75 / r : p->density;
        fprintf(f, "%ld %d %.17g %.17g %.17g %.17g 0\n", (perm ? v.tag[i] : i) + 1,
                r > rsplit ? 2 : 1, 2.0 * r, dens, x, y);
    }
    fprintf(f, "\nVelocities\n\n");
    for (long t = 0; t < n; t++) {
        long i = slot[t];
        fprintf(f, "%ld %.17g %.17g 0 0 0 %.17g\n", (perm ? v.tag[i] : i) + 1, v.vx[i], v.vy[i],
                v.w[i]);
    }
    free(slot);

    return close_tmp(f, tmp, path, why, whylen);
}

long rh_lammps_springs(const rh_sim *s)
{
    if (!s->prepared || !s->nl.hx) return 0;
    long k = 0;
    for (long q = 0; q < s->nl.npairs; q++)
        k += s->nl.hx[q] != 0.0 || s->nl.hy[q] != 0.0;
    return k;
}

/* Appends ",name" (or "name") to the list of settings the input does not reproduce. */
static void differ(char *list, size_t len, const char *name)
{
    size_t used = strlen(list);
    snprintf(list + used, len - used, "%s%s", used ? "," : "", name);
}

int rh_lammps_input_name_ok(const char *data, char *why, size_t whylen)
{
    for (const char *c = data; *c; c++)
        if (*c <= ' ' || *c == '#' || *c == '$' || *c == '"' || *c == '\'' || *c > '~') {
            snprintf(why, whylen,
                     "the data file's name '%.200s' has a character a LAMMPS input cannot "
                     "hold unquoted (space, #, $, quotes)",
                     data);
            return RH_EINVAL;
        }
    return 0;
}

int rh_lammps_write_input(const rh_sim *s, const char *path, const char *data, char *differs,
                          size_t dlen, char *why, size_t whylen)
{
    if (!rh_sim_prepared(s)) {
        snprintf(why, whylen, "no configuration to write: prepare the sample first");
        return RH_ESTATE;
    }
    int rc = rh_lammps_input_name_ok(data, why, whylen);
    if (rc < 0) return rc;
    const rh_params *p = rh_sim_params(s);
    rh_view v;
    rh_sim_view(s, &v);
    differs[0] = '\0';
    /* what `pair granular ... damping velocity`, `fix nve/sphere [disc]` and `fix deform`
     * reproduce exactly (docs/validation.md, "LAMMPS's conventions as core parameters") */
    const int disc = p->mass_model == RH_MASS_DISC;
    const int inertia_disc = p->inertia == 0.5, inertia_sphere = p->inertia == 0.4;
    if (!inertia_disc && !inertia_sphere) differ(differs, dlen, "inertia");
    if (p->dashpot != RH_DASHPOT_PLAIN) differ(differs, dlen, "dashpot");
    if (p->arm != RH_ARM_GRANULAR) differ(differs, dlen, "arm");
    if (p->coulomb != RH_COULOMB_TOTAL) differ(differs, dlen, "coulomb");
    if (p->veval != RH_VEVAL_HALF) differ(differs, dlen, "veval");
    if (p->lees != RH_LEES_LAMMPS) differ(differs, dlen, "lees");
    if (p->spring != RH_SPRING_ROTATE) differ(differs, dlen, "spring");
    /* pair granular's tangential damping is xgammat times the normal one */
    double xgt = 0.0;
    if (p->gt > 0.0) {
        if (p->gn > 0.0)
            xgt = p->gt / p->gn;
        else
            differ(differs, dlen, "gt");
    }
    const long springs = rh_lammps_springs(s);

    char *tmp = NULL;
    FILE *f = NULL;
    rc = open_tmp(path, &tmp, &f, why, whylen);
    if (rc < 0) return rc;
    const rh_obs *o = rh_sim_obs(s);
    fprintf(f,
            "# LAMMPS input written by rheod: the sample's model and driving for %s\n"
            "# (LAMMPS 29 Sep 2021, GRANULAR package; docs/validation.md).  Run it from the\n"
            "# folder that holds this file: lmp -in FILE [-var nsteps K] [-var every K]\n"
            "#\n"
            "# state: n %ld phi %.17g L %.17g gdot %.17g offset %.17g (the tilt xy of the data\n"
            "#   file, in [-L/2, L/2)), rheod step %ld strain %.17g\n",
            data, v.n, p->phi, v.L, v.gdot, v.offset, o->step, o->strain);
    fprintf(f,
            "# rheod settings this reproduces: mass=%s inertia=%.17g dashpot=plain arm=granular\n"
            "#   coulomb=total veval=half lees=lammps spring=rotate, kn gn kt gt mu zeta dt skin\n"
            "#   density as below.  Set these in rheod for agreement to round-off\n"
            "#   (set-param veval=half arm=granular lees=lammps).\n",
            disc ? "disc" : "sphere", inertia_sphere ? 0.4 : 0.5);
    if (differs[0])
        fprintf(f,
                "# NOT reproduced: the sample has other values of %s; LAMMPS runs the settings\n"
                "#   above instead (see docs/validation.md for what each changes).\n",
                differs);
    if (springs > 0 || p->mu > 0.0)
        fprintf(f,
                "# tangential springs: a data file cannot hold them; the %ld of the sample are\n"
                "#   dropped and LAMMPS starts every spring at zero (as rheod's import-lammps).\n",
                springs);
    fprintf(f, "\nvariable nsteps index 100\nvariable every index 10\n\n");
    fprintf(f,
            "units lj\n"
            "dimension 2\n"
            "atom_style sphere\n"
            "boundary p p p\n"
            "comm_modify vel yes\n"
            "atom_modify sort 0 0\n"
            "read_data %s\n",
            data);
    fprintf(f,
            "# %s masses exactly (the data file holds them per sphere volume)\n"
            "set group all %s %.17g\n",
            disc ? "disc masses pi R^2 rho" : "sphere masses 4/3 pi R^3 rho",
            disc ? "density/disc" : "density", p->density);
    fprintf(f,
            "# F_n = kn delta - gn v_n (no reduced mass), linear tangential spring capped at\n"
            "# mu |F_n| (total normal force); kt gt mu as rheod's\n"
            "pair_style granular\n"
            "pair_coeff * * hooke %.17g %.17g tangential linear_history %.17g %.17g %.17g "
            "damping velocity\n",
            p->kn, p->gn, p->kt, xgt, p->mu);
    fprintf(f,
            "timestep %.17g\n"
            "neighbor %.17g bin\n"
            "neigh_modify delay 0 every 1 check yes\n"
            "fix integ all nve/sphere%s\n",
            p->dt, p->skin, inertia_sphere ? "" : " disc");
    fprintf(f,
            "# drag to the affine flow v_x = gdot (y - ylo): rheod's zeta\n"
            "variable dragx atom -%.17g*(vx-(%.17g)*(y-ylo))\n"
            "variable dragy atom -%.17g*vy\n"
            "fix drag all addforce v_dragx v_dragy 0.0\n",
            p->zeta, v.gdot, p->zeta);
    if (v.gdot != 0.0)
        fprintf(f,
                "# Lees-Edwards shear at rheod's rate: the tilt goes on from the file's, flips\n"
                "# by L at L/2 (rheod's offset wraps at L: the same images)\n"
                "fix shear all deform 1 xy erate %.17g remap v flip yes\n",
                v.gdot);
    else
        fprintf(f, "# gdot = 0: no fix deform (the tilt stays as the file has it)\n");
    fprintf(f,
            "fix flat all enforce2d\n"
            "# stress as rheod's: velocities relative to the affine flow, sigma_xy = -P_xy,\n"
            "# p = (P_xx + P_yy)/2 over L^2\n"
            "compute tdef all %s\n"
            "compute P all pressure tdef\n"
            "variable sxy equal -c_P[4]\n"
            "variable p equal 0.5*(c_P[1]+c_P[2])\n"
            "thermo_style custom step v_sxy v_p c_P[1] c_P[2] c_P[4]\n"
            "thermo_modify format float %%.17g norm no\n"
            "thermo ${every}\n"
            "run ${nsteps}\n",
            v.gdot != 0.0 ? "temp/deform" : "temp");
    return close_tmp(f, tmp, path, why, whylen);
}

/* ------------------------------------------------------------------------------------ */
/* reading */

#define LD_LINE_MAX 1024
#define LD_MAX_TOK  16
/* the shortest Atoms line, "1 1 1 1 0 0 0\n": a header claiming more atoms than the file
 * can hold is refused before anything is allocated for them */
#define LD_MIN_ATOM_LINE 14

typedef struct {
    FILE *f;
    const char *path;
    long lineno;
    char raw[LD_LINE_MAX + 2]; /* the line as read (CR/LF stripped) */
    char *tok[LD_MAX_TOK];     /* tokens before any '#' */
    int ntok;
    const char *comment; /* text after '#', or NULL */
    char work[LD_LINE_MAX + 2];
    long long size; /* of the file (fstat), 0 when unknown */
    char *why;
    size_t whylen;
} ld_reader;

/* One line.  Returns 1 with a line, 0 at end of file, RH_EIO / RH_EINVAL on a read error,
 * a line that is too long or bytes that do not belong in a text file. */
static int ld_next_line(ld_reader *r, int title)
{
    size_t len = 0;
    int c, any = 0;
    while ((c = getc(r->f)) != EOF) {
        any = 1;
        if (c == '\n') break;
        if (len >= LD_LINE_MAX) {
            snprintf(r->why, r->whylen, "%.200s:%ld: line longer than %d bytes", r->path,
                     r->lineno + 1, LD_LINE_MAX);
            return RH_EINVAL;
        }
        if (c != '\t' && c != '\r' && (c < 0x20 || c > 0x7e)) {
            snprintf(r->why, r->whylen,
                     "%.200s:%ld: byte 0x%02x is not text: not a LAMMPS data file", r->path,
                     r->lineno + 1, (unsigned)c);
            return RH_EINVAL;
        }
        r->raw[len++] = (char)c;
    }
    if (ferror(r->f)) {
        snprintf(r->why, r->whylen, "%.200s: read error: %s", r->path, strerror(errno));
        return RH_EIO;
    }
    if (!any) return 0;
    while (len > 0 && r->raw[len - 1] == '\r')
        len--;
    r->raw[len] = '\0';
    r->lineno++;

    memcpy(r->work, r->raw, len + 1);
    char *hash = strchr(r->work, '#');
    r->comment = NULL;
    if (hash) {
        *hash = '\0';
        r->comment = r->raw + (hash - r->work) + 1;
    }
    r->ntok = 0;
    if (title) return 1; /* a title is free text */
    char *save = NULL;
    for (char *t = strtok_r(r->work, " \t\r", &save); t; t = strtok_r(NULL, " \t\r", &save)) {
        if (r->ntok == LD_MAX_TOK) {
            snprintf(r->why, r->whylen, "%.200s:%ld: too many words on a line", r->path, r->lineno);
            return RH_EINVAL;
        }
        r->tok[r->ntok++] = t;
    }
    return 1;
}

static int ld_next(ld_reader *r)
{
    return ld_next_line(r, 0);
}

/* Next non-blank line; end of file here means the file was cut short. */
static int ld_next_nonblank(ld_reader *r, const char *what)
{
    for (;;) {
        int rc = ld_next(r);
        if (rc < 0) return rc;
        if (rc == 0) {
            snprintf(r->why, r->whylen, "%.200s: file ends early (truncated?) while reading %s",
                     r->path, what);
            return RH_EIO;
        }
        if (r->ntok > 0) return 1;
    }
}

static int parse_real(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno == ERANGE || !isfinite(v)) return -1;
    for (const char *c = s; *c; c++) /* decimal numbers only: no hex floats, inf, nan */
        if (!strchr("0123456789+-.eE", *c)) return -1;
    *out = v;
    return 0;
}

static int parse_count(const char *s, long long *out)
{
    char *end;
    if (!*s || !strchr("0123456789", *s)) return -1;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (*end || errno == ERANGE || v < 0) return -1;
    *out = v;
    return 0;
}

static int bad(ld_reader *r, const char *msg)
{
    snprintf(r->why, r->whylen, "%.200s:%ld: %s: '%.80s'", r->path, r->lineno, msg, r->raw);
    return RH_EINVAL;
}

/* A line starting a section, or NULL. */
static const char *section_name(const ld_reader *r)
{
    static const char *const known[] = {"Atoms",
                                        "Velocities",
                                        "Masses",
                                        "Ellipsoids",
                                        "Lines",
                                        "Triangles",
                                        "Bodies",
                                        "Bonds",
                                        "Angles",
                                        "Dihedrals",
                                        "Impropers",
                                        "Pair Coeffs",
                                        "PairIJ Coeffs",
                                        "Bond Coeffs",
                                        "Angle Coeffs",
                                        "Dihedral Coeffs",
                                        "Improper Coeffs",
                                        "BondBond Coeffs",
                                        "BondAngle Coeffs",
                                        "MiddleBondTorsion Coeffs",
                                        "EndBondTorsion Coeffs",
                                        "AngleTorsion Coeffs",
                                        "AngleAngleTorsion Coeffs",
                                        "BondBond13 Coeffs",
                                        "AngleAngle Coeffs",
                                        NULL};
    if (r->ntok == 0 || !((r->tok[0][0] >= 'A' && r->tok[0][0] <= 'Z'))) return NULL;
    char name[64];
    size_t len = 0;
    for (int k = 0; k < r->ntok && k < 3; k++) {
        size_t tl = strlen(r->tok[k]);
        if (len + tl + 2 > sizeof name) return NULL;
        if (k) name[len++] = ' ';
        memcpy(name + len, r->tok[k], tl);
        len += tl;
        name[len] = '\0';
        for (int m = 0; known[m]; m++)
            if (strcmp(name, known[m]) == 0 && k == r->ntok - 1) return known[m];
    }
    return NULL;
}

typedef struct {
    long long natoms, ntypes;
    double lo[3], hi[3], tilt[3];
    int have_atoms, have_types, have_box[3], have_tilt;
} ld_header;

/* Header lines until the first section keyword (left in r).  Returns 1 at a section. */
static int read_header(ld_reader *r, ld_header *h)
{
    /* the first line is a title, whatever it says; a file without one is empty */
    int rc = ld_next_line(r, 1);
    if (rc < 0) return rc;
    if (rc == 0) {
        snprintf(r->why, r->whylen, "%.200s: empty file", r->path);
        return RH_EINVAL;
    }
    static const char *const topo[] = {"bonds", "angles",    "dihedrals", "impropers", "ellipsoids",
                                       "lines", "triangles", "bodies",    NULL};
    for (;;) {
        rc = ld_next(r);
        if (rc < 0) return rc;
        if (rc == 0) {
            snprintf(r->why, r->whylen,
                     "%.200s: no Atoms section (truncated or not a LAMMPS "
                     "data file)",
                     r->path);
            return r->lineno > 1 && h->have_atoms ? RH_EIO : RH_EINVAL;
        }
        if (r->ntok == 0) continue;
        if (section_name(r)) return 1;
        char **t = r->tok;
        int n = r->ntok;
        long long cnt;
        double a, b, c;
        if (n == 2 && strcmp(t[1], "atoms") == 0) {
            if (h->have_atoms) return bad(r, "atom count given twice");
            if (parse_count(t[0], &cnt) < 0) return bad(r, "bad atom count");
            h->natoms = cnt, h->have_atoms = 1;
        } else if (n == 3 && strcmp(t[1], "atom") == 0 && strcmp(t[2], "types") == 0) {
            if (h->have_types) return bad(r, "atom types given twice");
            if (parse_count(t[0], &cnt) < 0 || cnt < 1 || cnt > 1000000)
                return bad(r, "bad number of atom types");
            h->ntypes = cnt, h->have_types = 1;
        } else if (n == 4 && strlen(t[2]) == 3 && strlen(t[3]) == 3 && t[2][1] == 'l' &&
                   t[2][2] == 'o' && t[3][1] == 'h' && t[3][2] == 'i' && t[2][0] == t[3][0] &&
                   (t[2][0] == 'x' || t[2][0] == 'y' || t[2][0] == 'z')) {
            int d = t[2][0] - 'x';
            if (h->have_box[d]) return bad(r, "box bounds given twice");
            if (parse_real(t[0], &a) < 0 || parse_real(t[1], &b) < 0 || !(b > a))
                return bad(r, "bad box bounds");
            h->lo[d] = a, h->hi[d] = b, h->have_box[d] = 1;
        } else if (n == 6 && strcmp(t[3], "xy") == 0 && strcmp(t[4], "xz") == 0 &&
                   strcmp(t[5], "yz") == 0) {
            if (h->have_tilt) return bad(r, "tilt factors given twice");
            if (parse_real(t[0], &a) < 0 || parse_real(t[1], &b) < 0 || parse_real(t[2], &c) < 0)
                return bad(r, "bad tilt factors");
            h->tilt[0] = a, h->tilt[1] = b, h->tilt[2] = c, h->have_tilt = 1;
        } else {
            int ok = 0;
            for (int m = 0; topo[m]; m++) {
                if ((n == 2 && strcmp(t[1], topo[m]) == 0) ||
                    (n == 3 && strcmp(t[2], "types") == 0 &&
                     strncmp(t[1], topo[m], strlen(t[1])) == 0 &&
                     strlen(t[1]) + 1 == strlen(topo[m]))) {
                    if (parse_count(t[0], &cnt) < 0) return bad(r, "bad count");
                    if (cnt != 0)
                        return bad(r, "molecular topology or extended particles: not an "
                                      "atom_style sphere file");
                    ok = 1;
                    break;
                }
            }
            if (!ok) return bad(r, "unknown or unsupported header line");
        }
    }
}

/* Skips the count entry lines of a section LAMMPS may add that rheod has no use for. */
static int skip_entries(ld_reader *r, long long count, const char *what)
{
    for (long long k = 0; k < count; k++) {
        int rc = ld_next_nonblank(r, what);
        if (rc < 0) return rc;
        if (section_name(r)) return bad(r, "section ends early");
    }
    return 0;
}

typedef struct {
    double *x, *y, *rad, *dens, *vx, *vy, *w;
    unsigned char *seen_a, *seen_v;
} ld_arrays;

static void free_arrays(ld_arrays *a)
{
    free(a->x), free(a->y), free(a->rad), free(a->dens), free(a->vx), free(a->vy), free(a->w);
    free(a->seen_a), free(a->seen_v);
}

static int read_atoms(ld_reader *r, const ld_header *h, ld_arrays *a)
{
    const long long n = h->natoms;
    for (long long k = 0; k < n; k++) {
        int rc = ld_next_nonblank(r, "the Atoms section");
        if (rc < 0) return rc;
        if (section_name(r)) return bad(r, "Atoms section has fewer lines than atoms");
        if (r->ntok != 7 && r->ntok != 10)
            return bad(r, "an Atoms line of atom_style sphere has 7 or 10 columns (id type "
                          "diameter density x y z [ix iy iz])");
        long long id, type, img;
        double d, rho, x, y, z;
        if (parse_count(r->tok[0], &id) < 0 || id < 1 || id > n)
            return bad(r, "atom id must be 1..N");
        if (parse_count(r->tok[1], &type) < 0 || type < 1 || type > h->ntypes)
            return bad(r, "atom type out of range");
        if (parse_real(r->tok[2], &d) < 0 || !(d > 0)) return bad(r, "bad diameter");
        if (parse_real(r->tok[3], &rho) < 0 || !(rho > 0)) return bad(r, "bad density");
        if (parse_real(r->tok[4], &x) < 0 || parse_real(r->tok[5], &y) < 0 ||
            parse_real(r->tok[6], &z) < 0)
            return bad(r, "bad coordinates");
        for (int m = 7; m < r->ntok; m++) {
            char *end;
            errno = 0;
            img = strtoll(r->tok[m], &end, 10);
            if (*end || end == r->tok[m] || errno == ERANGE) return bad(r, "bad image flag");
        }
        (void)img;
        if (z != 0.0) return bad(r, "z must be 0 in a 2D configuration");
        long i = (long)(id - 1);
        if (a->seen_a[i]) return bad(r, "atom id appears twice");
        a->seen_a[i] = 1;
        a->x[i] = x - h->lo[0];
        a->y[i] = y - h->lo[1];
        a->rad[i] = 0.5 * d;
        a->dens[i] = rho;
    }
    return 0;
}

static int read_velocities(ld_reader *r, const ld_header *h, ld_arrays *a)
{
    const long long n = h->natoms;
    for (long long k = 0; k < n; k++) {
        int rc = ld_next_nonblank(r, "the Velocities section");
        if (rc < 0) return rc;
        if (section_name(r)) return bad(r, "Velocities section has fewer lines than atoms");
        if (r->ntok != 7)
            return bad(r, "a Velocities line of atom_style sphere has 7 columns (id vx vy vz "
                          "wx wy wz)");
        long long id;
        double v[6];
        if (parse_count(r->tok[0], &id) < 0 || id < 1 || id > n)
            return bad(r, "atom id must be 1..N");
        for (int m = 0; m < 6; m++)
            if (parse_real(r->tok[m + 1], &v[m]) < 0) return bad(r, "bad velocity");
        if (v[2] != 0.0 || v[3] != 0.0 || v[4] != 0.0)
            return bad(r, "vz, wx and wy must be 0 in a 2D configuration");
        long i = (long)(id - 1);
        if (a->seen_v[i]) return bad(r, "atom id appears twice in Velocities");
        a->seen_v[i] = 1;
        a->vx[i] = v[0];
        a->vy[i] = v[1];
        a->w[i] = v[5];
    }
    return 0;
}

static int read_file(rh_sim *s, ld_reader *r, ld_arrays *a)
{
    ld_header h;
    memset(&h, 0, sizeof h);
    int rc = read_header(r, &h);
    if (rc < 0) return rc;
    if (!h.have_atoms || !h.have_types)
        return bad(r, "header lacks the 'atoms' or 'atom types' line before the first section");
    for (int d = 0; d < 3; d++)
        if (!h.have_box[d]) {
            snprintf(r->why, r->whylen, "%.200s: header lacks the %clo %chi line", r->path, 'x' + d,
                     'x' + d);
            return RH_EINVAL;
        }
    const double Lx = h.hi[0] - h.lo[0], Ly = h.hi[1] - h.lo[1];
    if (fabs(Lx - Ly) > 1e-12 * Lx) {
        snprintf(r->why, r->whylen, "%.200s: the box is %.17g x %.17g; rheod needs a square box",
                 r->path, Lx, Ly);
        return RH_EINVAL;
    }
    if (!(h.lo[2] <= 0.0 && h.hi[2] >= 0.0)) {
        snprintf(r->why, r->whylen, "%.200s: zlo..zhi must contain z = 0", r->path);
        return RH_EINVAL;
    }
    if (h.tilt[1] != 0.0 || h.tilt[2] != 0.0) {
        snprintf(r->why, r->whylen, "%.200s: xz and yz tilts must be 0 (2D)", r->path);
        return RH_EINVAL;
    }
    /* the tilt is the Lees-Edwards offset: LAMMPS's image across y is shifted by +xy in x,
     * as rheod's is by +offset; any multiple of Lx is no tilt (rh_sim_set_configuration_le
     * reduces it into [0, L)).  A tilt beyond a few box lengths is no state LAMMPS writes
     * (flip keeps it within Lx/2; without flip it is refused beyond Lx/2 by read_data) and
     * would lose digits in the reduction: refused. */
    if (!(fabs(h.tilt[0]) <= 64.0 * Lx)) {
        snprintf(r->why, r->whylen,
                 "%.200s: tilt xy = %.17g is more than 64 box lengths (Lx = %.17g)", r->path,
                 h.tilt[0], Lx);
        return RH_EINVAL;
    }
    if (r->size > 0 && h.natoms > r->size / LD_MIN_ATOM_LINE) {
        snprintf(r->why, r->whylen,
                 "%.200s: %lld atoms cannot fit in a file of %lld bytes (truncated?)", r->path,
                 h.natoms, r->size);
        return RH_EIO;
    }
    if (h.natoms != (long long)rh_sim_params(s)->n) {
        snprintf(r->why, r->whylen, "%.200s holds %lld atoms but the sample has n=%ld", r->path,
                 h.natoms, rh_sim_params(s)->n);
        return RH_EINVAL;
    }
    const size_t n = (size_t)h.natoms;
    const size_t nb = n ? n : 1;
    a->x = calloc(nb, sizeof(double)), a->y = calloc(nb, sizeof(double));
    a->rad = calloc(nb, sizeof(double)), a->dens = calloc(nb, sizeof(double));
    a->vx = calloc(nb, sizeof(double)), a->vy = calloc(nb, sizeof(double));
    a->w = calloc(nb, sizeof(double));
    a->seen_a = calloc(nb, 1), a->seen_v = calloc(nb, 1);
    if (!a->x || !a->y || !a->rad || !a->dens || !a->vx || !a->vy || !a->w || !a->seen_a ||
        !a->seen_v) {
        snprintf(r->why, r->whylen, "out of memory reading %lld atoms", h.natoms);
        return RH_ENOMEM;
    }

    int got_atoms = 0, got_vel = 0, got_pair = 0, got_pairij = 0;
    for (;;) {
        /* r holds a section keyword line */
        const char *sec = section_name(r);
        if (!sec) return bad(r, "expected a section keyword");
        if (strcmp(sec, "Atoms") == 0) {
            if (got_atoms) return bad(r, "second Atoms section");
            if (r->comment) {
                char style[32] = "";
                if (sscanf(r->comment, " %31s", style) == 1 && strcmp(style, "sphere") != 0)
                    return bad(r, "atom style is not sphere");
            }
            if ((rc = read_atoms(r, &h, a)) < 0) return rc;
            got_atoms = 1;
        } else if (strcmp(sec, "Velocities") == 0) {
            if (got_vel) return bad(r, "second Velocities section");
            if ((rc = read_velocities(r, &h, a)) < 0) return rc;
            got_vel = 1;
        } else if (strcmp(sec, "Pair Coeffs") == 0) {
            if (got_pair) return bad(r, "second Pair Coeffs section");
            if ((rc = skip_entries(r, h.ntypes, "the Pair Coeffs section")) < 0) return rc;
            got_pair = 1;
        } else if (strcmp(sec, "PairIJ Coeffs") == 0) {
            if (got_pairij) return bad(r, "second PairIJ Coeffs section");
            if ((rc = skip_entries(r, h.ntypes * (h.ntypes + 1) / 2, "the PairIJ Coeffs section")) <
                0)
                return rc;
            got_pairij = 1;
        } else {
            return bad(r, "section not supported for atom_style sphere (rheod reads Atoms, "
                          "Velocities, Pair Coeffs, PairIJ Coeffs)");
        }
        rc = ld_next(r);
        while (rc == 1 && r->ntok == 0)
            rc = ld_next(r);
        if (rc < 0) return rc;
        if (rc == 0) break;
        if (!section_name(r)) return bad(r, "more lines than the section's count");
    }
    if (!got_atoms) {
        snprintf(r->why, r->whylen, "%.200s: no Atoms section", r->path);
        return RH_EINVAL;
    }
    if (n == 0) {
        snprintf(r->why, r->whylen, "%.200s: no atoms", r->path);
        return RH_EINVAL;
    }

    /* masses: the density column is mass / (4/3 pi r^3) */
    const rh_params *p = rh_sim_params(s);
    const int disc = p->mass_model == RH_MASS_DISC;
    for (size_t i = 0; i < n; i++) {
        double want = disc ? p->density * 0.75 / a->rad[i] : p->density;
        if (!(fabs(a->dens[i] / want - 1.0) <= 1e-9)) {
            double alt = disc ? p->density : p->density * 0.75 / a->rad[i];
            snprintf(r->why, r->whylen,
                     "%.200s: atom %zu has density %.17g in the file, but mass=%s density=%.17g "
                     "means %.17g per sphere volume%s",
                     r->path, i + 1, a->dens[i], disc ? "disc" : "sphere", p->density, want,
                     fabs(a->dens[i] / alt - 1.0) <= 1e-9
                         ? (disc ? " (the file has sphere masses: set mass=sphere)"
                                 : " (the file has disc masses: set mass=disc)")
                         : "");
            return RH_EINVAL;
        }
    }
    char w[256];
    rc = rh_sim_set_configuration_le(s, Lx, h.tilt[0], a->x, a->y, a->rad, got_vel ? a->vx : NULL,
                                     got_vel ? a->vy : NULL, got_vel ? a->w : NULL, w, sizeof w);
    if (rc < 0) snprintf(r->why, r->whylen, "%.200s: %s", r->path, w);
    return rc;
}

/* Opens path for reading only when it is a regular file.  The open itself is non-blocking
 * (a FIFO with no writer would block it, a device may do anything on open or read) and the
 * check looks at what was opened (fstat), not at the name, so the name cannot be swapped in
 * between.  Returns NULL with a message in why. */
static FILE *open_regular(const char *path, char *why, size_t whylen)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
        snprintf(why, whylen, "cannot open %.200s: %s", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    int flags;
    if (fstat(fd, &st) != 0) {
        snprintf(why, whylen, "cannot open %.200s: %s", path, strerror(errno));
    } else if (S_ISDIR(st.st_mode)) {
        snprintf(why, whylen, "%.200s is a directory", path);
    } else if (!S_ISREG(st.st_mode)) {
        snprintf(why, whylen, "%.200s is not a regular file (a FIFO, socket or device)", path);
    } else if ((flags = fcntl(fd, F_GETFL)) < 0 || fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) < 0) {
        snprintf(why, whylen, "cannot open %.200s: %s", path, strerror(errno));
    } else {
        FILE *f = fdopen(fd, "r");
        if (f) return f;
        snprintf(why, whylen, "cannot open %.200s: %s", path, strerror(errno));
    }
    close(fd);
    return NULL;
}

/* A reader on path, a regular file (open_regular); 0, RH_EIO or RH_ENOMEM. */
static int open_reader(const char *path, ld_reader **out, char *why, size_t whylen)
{
    FILE *f = open_regular(path, why, whylen);
    if (!f) return RH_EIO;
    ld_reader *r = calloc(1, sizeof *r);
    if (!r) {
        fclose(f);
        snprintf(why, whylen, "out of memory");
        return RH_ENOMEM;
    }
    struct stat st;
    r->size = fstat(fileno(f), &st) == 0 ? (long long)st.st_size : 0;
    r->f = f, r->path = path, r->why = why, r->whylen = whylen;
    *out = r;
    return 0;
}

int rh_lammps_atoms(const char *path, long *natoms, char *why, size_t whylen)
{
    ld_reader *r = NULL;
    int orc = open_reader(path, &r, why, whylen);
    if (orc < 0) return orc;
    ld_header h;
    memset(&h, 0, sizeof h);
    int rc = read_header(r, &h);
    if (rc >= 0 && !h.have_atoms) {
        snprintf(why, whylen, "%.200s: header lacks the 'atoms' line before the first section",
                 path);
        rc = RH_EINVAL;
    }
    const rh_param_desc *d = rh_params_find("n");
    if (rc >= 0 && !(h.natoms >= (long long)d->min && h.natoms <= (long long)d->max)) {
        snprintf(why, whylen, "%.200s holds %lld atoms: rheod takes %g to %g", path, h.natoms,
                 d->min, d->max);
        rc = RH_ERANGE;
    }
    if (rc >= 0 && r->size > 0 && h.natoms > r->size / LD_MIN_ATOM_LINE) {
        snprintf(why, whylen, "%.200s: %lld atoms cannot fit in a file of %lld bytes (truncated?)",
                 path, h.natoms, r->size);
        rc = RH_EIO;
    }
    if (rc >= 0) *natoms = (long)h.natoms;
    fclose(r->f);
    free(r);
    return rc < 0 ? rc : 0;
}

int rh_lammps_read(rh_sim *s, const char *path, char *why, size_t whylen)
{
    ld_reader *r = NULL;
    int orc = open_reader(path, &r, why, whylen);
    if (orc < 0) return orc;
    FILE *f = r->f;
    ld_arrays a;
    memset(&a, 0, sizeof a);
    int rc = read_file(s, r, &a);
    free_arrays(&a);
    free(r);
    fclose(f);
    return rc;
}
