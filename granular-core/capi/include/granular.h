/* granular-core's contact laws from C (the granular-capi crate). Link with
 * libgranular_capi.a (and -lpthread -ldl -lm) or libgranular_capi.so.
 *
 * Units are the caller's. Every function returns a status; on an error,
 * granular_last_error() gives a message naming the value and the limit. No
 * function panics across the boundary. */
#ifndef GRANULAR_H
#define GRANULAR_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes. */
#define GRANULAR_OK 0
#define GRANULAR_INVALID_PARAMETER 1 /* a law parameter out of its range */
#define GRANULAR_INVALID_STATE 2     /* NaN state, coincident centres, too deep an overlap, dt <= 0 */
#define GRANULAR_NULL_POINTER 3
#define GRANULAR_PANIC 4             /* a bug in granular: please report the message */

/* Normal models. */
#define GRANULAR_HOOKE 0 /* LAMMPS gran/hooke/history */
#define GRANULAR_HERTZ 1 /* LAMMPS gran/hertz/history */

/* A sphere: position, velocity, angular velocity, radius, mass (INFINITY for a wall grain). */
typedef struct granular_body {
    double position[3];
    double velocity[3];
    double angular_velocity[3];
    double radius;
    double mass;
} granular_body;

/* The energy ledger of one evaluation (granular_core::ContactLedger): stored energies after it,
 * viscous powers (integrate over the time the force acts), energies moved in this step; and
 * sliding_power, the paper's Eq. 8 split: -F_t . v_t while the contact is at the Coulomb limit,
 * 0 while it sticks (part of the losses above, not added to them; 0 without the ledger). */
typedef struct granular_ledger {
    double normal_elastic;
    double tangential_elastic;
    double normal_viscous_power;
    double tangential_viscous_power;
    double coulomb_sliding;
    double stiffness_change;
    double history_projection;
    double sliding_power;
} granular_ledger;

/* What one evaluation gives: the force on i (j receives its negative), the torques on i and j,
 * the normal force along n (positive repulsive), the ledger, and the spring energy released when
 * a contact opened (its history is then zeroed). */
typedef struct granular_outcome {
    double force[3];
    double torque_i[3];
    double torque_j[3];
    double normal_force;
    granular_ledger ledger;
    double released;
    int32_t in_contact;
} granular_outcome;

/* A contact law (opaque). */
typedef struct granular_law granular_law;

/* A LAMMPS gran/{hooke,hertz}/history law: kn, kt, gamma_n, gamma_t, xmu as LAMMPS's pair_style
 * arguments (dampflag 1). clamp != 0 clamps the normal force at zero (LAMMPS limit_damping);
 * clamp == 0 lets it turn attractive, as LAMMPS's classic styles. */
int32_t granular_law_new(int32_t normal, double kn, double kt, double gamma_n, double gamma_t,
                         double xmu, int32_t clamp, granular_law **law);

/* Free a law (NULL is ignored). */
void granular_law_free(granular_law *law);

/* Doubles of contact history the law needs per pair (zero-initialise them). */
size_t granular_law_history_doubles(const granular_law *law);

/* Evaluate the contact of i with j over a step dt: forces from the current positions and
 * velocities, the history advanced by v_t dt in place. A pair not in overlap gives zero forces,
 * zeroes its history and reports the spring energy released. dt == 0 is a pass in which no time
 * passes (LAMMPS's setup force pass): the held spring gives its force and is not advanced, but
 * the Coulomb limit still truncates it; dt < 0 or NaN is an error. */
int32_t granular_contact_evaluate(const granular_law *law, const granular_body *i,
                                  const granular_body *j, double dt, double *history,
                                  granular_outcome *out);

/* Evaluate n contacts in one call: contact k between i[k] and j[k], its history at history[k]
 * (granular_law_history_doubles doubles, no two contacts sharing one), its outcome into out[k];
 * each contact gets what granular_contact_evaluate gives it alone, bit for bit. book_ledger == 0
 * evaluates forces only (the outcome's ledger and released are zero), several contacts at a
 * time in SIMD lanes; book_ledger != 0 books the ledger, one contact at a time. The bodies, the
 * histories and dt are checked before anything is evaluated: a refusal names the contact and
 * nothing is written. A contact refused in its evaluation (coincident centres, too deep an
 * overlap, a force out of range) keeps its history and gets a zero outcome, the others are
 * evaluated, and the status and message are those of the first contact refused. n == 0 reads
 * nothing. */
int32_t granular_contacts_evaluate(const granular_law *law, size_t n, const granular_body *i,
                                   const granular_body *j, double dt, double *const *history,
                                   int32_t book_ledger, granular_outcome *out);

/* LAMMPS's per-atom arrays, as `atom` holds them: nall = nlocal + nghost atoms, the owned
 * first; vectors 3 doubles an atom (atom->x[0], atom->v[0], ...). mask NULL: no atom frozen;
 * otherwise an atom with mask & freeze_bit is frozen (infinite mass, as fix freeze). f and torque
 * are added to. */
typedef struct granular_atoms {
    int32_t nlocal;
    int32_t nall;
    const double *x;
    const double *v;
    const double *omega;
    const double *radius;
    const double *rmass;
    const int32_t *mask;
    int32_t freeze_bit;
    double *f;
    double *torque;
} granular_atoms;

/* A LAMMPS half neighbour list (list->inum, ilist, numneigh, firstneigh and NEIGHMASK) with
 * fix neigh/history's touch flags and histories (firstflag, firstvalue:
 * granular_law_history_doubles doubles a pair). numneigh, firstneigh, firsttouch and firstvalue
 * are indexed by owned atom; ilist names each owned atom at most once. */
typedef struct granular_neighbours {
    int32_t inum;
    const int32_t *ilist;
    const int32_t *numneigh;
    const int32_t *const *firstneigh;
    int32_t neighmask;
    int32_t *const *firsttouch;
    double *const *firstvalue;
} granular_neighbours;

/* What granular_lammps_compute adds up over its contacts, a pair across ranks (newton off, a
 * ghost neighbour) counted half: the ledger's energies of this step and the elastic energy
 * stored after it, and sliding, Eq. 8's sliding energy sliding_power * dt (book_ledger != 0;
 * otherwise 0); contacts, the contacts in overlap evaluated (either way); and the virial sum_pairs del_a F_b in
 * ev_tally_xyz's order xx, yy, zz, xy, xz, yz (virial != 0; otherwise 0). */
typedef struct granular_sums {
    double normal_viscous;
    double tangential_viscous;
    double coulomb_sliding;
    double history_projection;
    double history_discarded;
    double stiffness_change;
    double elastic;
    double sliding;
    double contacts;
    double virial[6];
} granular_sums;

/* One force pass of a LAMMPS pair style on LAMMPS's own arrays: every pair of the half list
 * tested as gran/hertz/history tests it (in contact when rsq < (R_i + R_j)^2; a pair apart has
 * its touch flag and history zeroed, booking the spring energy released when it had touched),
 * every contact evaluated in its history slot, its force and torques added to atom i and, with
 * newton_pair or an owned j, to atom j; each contact bit for bit what
 * granular_contact_evaluate gives it. dt == 0 is the setup pass (as granular_contact_evaluate).
 * book_ledger == 0 computes forces only: no ledger arithmetic. The atoms are checked first
 * (finite state, positive radii, positive or frozen masses): a refusal names the atom and
 * nothing is written. A contact the law refuses (coincident centres, too deep an overlap, two
 * frozen atoms) adds nothing and keeps its history; the rest are evaluated and the status names
 * the first such pair. ilist is checked before anything is written (an atom not owned, or listed
 * twice); a row found malformed during the pass (a negative numneigh, a neighbour index past
 * nall) stops it there, the rows before it already added: the call's results are then not to be
 * used. Forces, torques and sums are checked after the pass: a non-finite one
 * (a history or state out of f64's range) is refused naming the atom; the call's results are
 * then not to be used. On an error *sums is zero. */
int32_t granular_lammps_compute(const granular_law *law, const granular_atoms *atoms,
                                const granular_neighbours *list, double dt, int32_t newton_pair,
                                int32_t book_ledger, int32_t virial, granular_sums *sums);

/* The message of this thread's last error: copies at most len - 1 bytes and a NUL into buffer
 * (when buffer is not NULL) and returns the message's full length. */
size_t granular_last_error(char *buffer, size_t len);

#ifdef __cplusplus
}
#endif

#endif
