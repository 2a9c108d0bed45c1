/* A head-on collision of two DS1 spheres (d = 1, rho = 1) through the C ABI, integrated by
 * velocity Verlet until they separate; prints the restitution coefficient and the ledger's
 * dissipation. Also checks that errors come back as codes with a message. */
#include "granular.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv) {
    double speed = argc > 1 ? atof(argv[1]) : 0.1;
    granular_law *law = NULL;
    char message[256];
    /* A negative stiffness is refused with a message naming it. */
    if (granular_law_new(GRANULAR_HERTZ, -1.0, 1.0, 0.0, 0.0, 0.4, 1, &law) !=
        GRANULAR_INVALID_PARAMETER) {
        fprintf(stderr, "a negative Kn was accepted\n");
        return 1;
    }
    granular_last_error(message, sizeof message);
    printf("error %s\n", message);
    if (granular_law_new(GRANULAR_HERTZ, 1e5, 1e5 * 2.0 / 7.0, 2000.0, 1000.0, 0.4, 1, &law) !=
        GRANULAR_OK) {
        granular_last_error(message, sizeof message);
        fprintf(stderr, "law: %s\n", message);
        return 1;
    }
    double history[8] = {0};
    size_t slots = granular_law_history_doubles(law);
    double mass = M_PI / 6.0, radius = 0.5, dt = 1e-5;
    granular_body a = {{-0.5, 0, 0}, {0.5 * speed, 0, 0}, {0, 0, 0}, radius, mass};
    granular_body b = {{0.5, 0, 0}, {-0.5 * speed, 0, 0}, {0, 0, 0}, radius, mass};
    granular_outcome out;
    double dissipated = 0.0, force = 0.0, previous_power = 0.0;
    int touched = 0, steps = 0;
    for (; steps < 10000000; ++steps) {
        /* half kick, drift, new force, half kick (the force's power booked by the trapezoid) */
        a.velocity[0] += 0.5 * dt * force / mass;
        b.velocity[0] -= 0.5 * dt * force / mass;
        a.position[0] += dt * a.velocity[0];
        b.position[0] += dt * b.velocity[0];
        if (granular_contact_evaluate(law, &a, &b, dt, history, &out) != GRANULAR_OK) {
            granular_last_error(message, sizeof message);
            fprintf(stderr, "evaluate: %s\n", message);
            return 1;
        }
        force = out.force[0];
        a.velocity[0] += 0.5 * dt * force / mass;
        b.velocity[0] -= 0.5 * dt * force / mass;
        double power = out.ledger.normal_viscous_power + out.ledger.tangential_viscous_power;
        dissipated += 0.5 * dt * (power + previous_power);
        previous_power = power;
        if (out.in_contact) touched = 1;
        if (touched && !out.in_contact) break;
    }
    double e = (b.velocity[0] - a.velocity[0]) / speed;
    printf("slots %zu\nrestitution %.17g\ndissipated %.17g\nsteps %d\n", slots, e, dissipated,
           steps);
    /* A batch of two contacts in overlap gives each what one call gives it, bit for bit. */
    granular_body pair_i[2] = {a, a}, pair_j[2] = {b, b};
    pair_i[0].position[0] = pair_i[1].position[0] = -0.499;
    pair_j[0].position[0] = pair_j[1].position[0] = 0.499;
    pair_i[1].velocity[1] = 0.01;
    double springs[2][4] = {{1e-4, 0, 0, 1}, {1e-4, 0, 0, 1}}, alone[2][4];
    memcpy(alone, springs, sizeof alone);
    double *slot_of[2] = {springs[0], springs[1]};
    granular_outcome batch[2], single;
    for (int book = 0; book < 2; ++book) {
        memcpy(springs, alone, sizeof alone);
        if (granular_contacts_evaluate(law, 2, pair_i, pair_j, dt, slot_of, book, batch) !=
            GRANULAR_OK) {
            granular_last_error(message, sizeof message);
            fprintf(stderr, "batch: %s\n", message);
            return 1;
        }
        for (int k = 0; k < 2; ++k) {
            double h[4];
            memcpy(h, alone[k], sizeof h);
            granular_contact_evaluate(law, &pair_i[k], &pair_j[k], dt, h, &single);
            if (memcmp(batch[k].force, single.force, sizeof single.force) != 0 ||
                memcmp(h, springs[k], sizeof h) != 0) {
                fprintf(stderr, "batch contact %d (ledger %d) differs from one call\n", k, book);
                return 1;
            }
        }
    }
    printf("batch agrees\n");
    /* NaN state is refused. */
    a.position[0] = NAN;
    if (granular_contact_evaluate(law, &a, &b, dt, history, &out) != GRANULAR_INVALID_STATE) {
        fprintf(stderr, "a NaN position was accepted\n");
        return 1;
    }
    granular_last_error(message, sizeof message);
    printf("error %s\n", message);
    granular_law_free(law);
    return 0;
}
