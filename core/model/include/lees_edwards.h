/* The Lees-Edwards boundary of a square periodic box of side L sheared at rate gdot along
 * x (velocity gradient along y): the one home of its three operations, on plain numbers.
 *
 * The image of the box above is shifted by the offset off = (gdot L t mod L), kept in
 * [0, L), and moves with v_x + gdot L; the one below by -off, with v_x - gdot L.  So:
 *   - a separation r_i - r_j whose |dy| exceeds L/2 is taken to j's image across the
 *     boundary: (dx - off, dy - L) when dy > L/2 (j's image above), (dx + off, dy + L)
 *     when dy < -L/2, and the velocity of that image differs from j's by +-gdot L
 *     (rh_le_min_image; its x wrap follows);
 *   - a point that leaves through the top comes back at the bottom at x - off with
 *     v_x - gdot L, and through the bottom at the top at x + off with v_x + gdot L
 *     (rh_le_cross_x, rh_le_wrap);
 *   - the offset advances by gdot dt L per step, taken back into [0, L)
 *     (rh_le_offset_advance; rh_le_offset_reduce for an offset set or rescaled).
 * The callers: state.h's rh_le_image (the sample's image: every pair loop of the model,
 * the force loop's first pass included), neighbor.c's cell stencil (rh_le_cross_x),
 * integrate.c's wrap and offset, prepare.c's imported and rescaled offsets, analysis/corr.c's pair
 * distances (rh_le_min_image_any).  The force loop had a fast path of its own (the x wrap inside
 * the rare sheared branch); it gave the same bits (tests/test_lees_edwards.c keeps it as the check)
 * and did not pay: at N = 2500, mu = 1, one thread, 40000 steps, 1.68 CPU s with it against 1.66 s
 * with rh_le_min_image, five rounds each, interleaved (rheod-bench speed, on a shared 2-core VM).
 * Pure functions of their arguments: the model's public header, which analysis/ uses too. */
#ifndef RH_LEES_EDWARDS_H
#define RH_LEES_EDWARDS_H

#include <math.h>

/* The minimum image of (dx, dy) = r_i - r_j, for positions in the box or up to L beyond it
 * (|dx| < 2L after the shift by the offset: two conditional wraps suffice); off in [0, L),
 * shift = gdot L.  Returns the x-velocity of j's image less j's (0, -shift or +shift: to be
 * added to v_i - v_j).  The reference every other form is tested against
 * (tests/test_lees_edwards.c). */
static inline double rh_le_min_image(double L, double off, double shift, double *dx, double *dy)
{
    const double half = 0.5 * L;
    double dvx = 0.0;
    if (*dy > half) {
        *dy -= L;
        *dx -= off;
        dvx = -shift;
    } else if (*dy < -half) {
        *dy += L;
        *dx += off;
        dvx = shift;
    }
    if (*dx > half) *dx -= L;
    if (*dx > half) *dx -= L;
    if (*dx < -half) *dx += L;
    if (*dx < -half) *dx += L;
    return dvx;
}

/* The same for separations of any size in x (positions not wrapped into the box, offsets
 * not taken into [0, L): analysis/corr.c's contract): the x wrap is a rounding of dx / L
 * to the nearest integer instead of two conditional ones; |dy| must still be below 3L/2. */
static inline double rh_le_min_image_any(double L, double off, double shift, double *dx, double *dy)
{
    double dvx = 0.0;
    if (*dy > 0.5 * L) {
        *dy -= L;
        *dx -= off;
        dvx = -shift;
    } else if (*dy < -0.5 * L) {
        *dy += L;
        *dx += off;
        dvx = shift;
    }
    *dx -= L * rint(*dx / L);
    return dvx;
}

/* The x at which a point crossing the sheared boundary comes back: through the top
 * (dir > 0) at x - off, through the bottom (dir < 0) at x + off (not wrapped into [0, L)).
 * Also where a cell stencil looks for the neighbours of x across the boundary: those of the
 * row above the top lie near x - off in the bottom row's coordinates. */
static inline double rh_le_cross_x(double x, int dir, double off)
{
    return dir > 0 ? x - off : x + off;
}

/* The wrap of a point that left the box by less than L: y back into [0, L), x shifted by
 * the offset (rh_le_cross_x) and wrapped, *vx changed by -+shift (shift = gdot L).
 * Returns 1 when the point is inside the box after it, 0 when it is not (it moved more
 * than L, or is NaN: the caller deals with it). */
static inline int rh_le_wrap(double L, double off, double shift, double *x, double *y, double *vx)
{
    double xi = *x, yi = *y;
    if (yi >= L) {
        yi -= L, xi = rh_le_cross_x(xi, 1, off), *vx -= shift;
    } else if (yi < 0.0) {
        yi += L, xi = rh_le_cross_x(xi, -1, off), *vx += shift;
        if (yi >= L) yi = nextafter(L, 0.0); /* -tiny + L rounded up to L */
    }
    /* after the shift |x| < 3L unless the point moved more than L */
    xi += xi < 0.0 ? L : 0.0;
    xi += xi < 0.0 ? L : 0.0;
    xi -= xi >= L ? L : 0.0;
    xi -= xi >= L ? L : 0.0;
    *x = xi, *y = yi;
    return xi >= 0.0 && xi < L && yi >= 0.0 && yi < L;
}

/* An offset taken back into [0, L), the range the integrator keeps it in (a tilt of L is
 * no tilt): one subtraction or addition when off is within L of that range, otherwise the
 * exact remainder (fmod is exact; the final fmod catches off + L rounding up to L). */
static inline double rh_le_offset_reduce(double L, double off)
{
    if (off >= L) off -= L;
    if (off < 0.0) off += L;
    if (off >= L || off < 0.0) off = fmod(fmod(off, L) + L, L);
    return off;
}

/* The offset one step later: off + d (d = gdot dt L, of either sign) taken back into
 * [0, L) (one subtraction or addition; a remainder only at huge rates). */
static inline double rh_le_offset_advance(double L, double off, double d)
{
    return rh_le_offset_reduce(L, off + d);
}

#endif
