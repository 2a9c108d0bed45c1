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
 * viscous powers (integrate over the time the force acts), energies moved in this step. */
typedef struct granular_ledger {
    double normal_elastic;
    double tangential_elastic;
    double normal_viscous_power;
    double tangential_viscous_power;
    double coulomb_sliding;
    double stiffness_change;
    double history_projection;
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

/* The message of this thread's last error: copies at most len - 1 bytes and a NUL into buffer
 * (when buffer is not NULL) and returns the message's full length. */
size_t granular_last_error(char *buffer, size_t len);

#ifdef __cplusplus
}
#endif

#endif
