/* The speed yardstick of needlebath: a plain single-threaded C loop of the exact contact DSMC
 * of one needle (docs/physics.md, "DSMC of the homogeneous Boltzmann equation"). It is not part
 * of the package; it tells how fast a straightforward compiled loop runs on the machine at hand,
 * so that the project's speeds can be quoted as ratios to it, measured in the same run.
 *
 * usage: yardstick ALPHA MASS_RATIO INERTIA DENSITY COLLISIONS
 * prints: gT=<M v^2/2 / T> gR=<I omega^2 / T>  <R> Mcoll/s cand/coll=<candidates per collision>
 * where R is collisions per CPU second (clock()) in millions, the burn-in included.
 *
 * Reduced units M = L = T = 1. Lewis-Shedler thinning of the time-dependent collision rate of the
 * turning needle: candidates at the constant bound R_max = n L (B + E|Y|), B = |v| + |omega| L/2,
 * the needle turned to the candidate time, the contact lambda uniform on the needle, the point's
 * normal velocity Y drawn from a density proportional to (B + |Y|) phi(Y) (a Gaussian/Rayleigh
 * mixture), accepted with probability |g| / (B + |Y|), g = v.u_perp + lambda omega - Y; the
 * contact's normal impulse J = -(1 + alpha) g / (1/m + 1/M + lambda^2 / I). Temperatures are time
 * averages over the free flights after a burn-in of BURN_IN collisions.
 * Generator: xoshiro256** (Blackman & Vigna), normals by Marsaglia's polar method. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define BURN_IN 10000L

static uint64_t state[4] = {12345, 678910, 111213, 141516};

static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static inline uint64_t next(void) {
    const uint64_t result = rotl(state[1] * 5, 7) * 9, t = state[1] << 17;
    state[2] ^= state[0];
    state[3] ^= state[1];
    state[1] ^= state[2];
    state[0] ^= state[3];
    state[2] ^= t;
    state[3] = rotl(state[3], 45);
    return result;
}

static inline double uniform(void) { return (next() >> 11) * 0x1.0p-53; }

static inline double normal(void) {  /* one of the polar pair; the other is not kept */
    double u, v, q;
    do {
        u = 2 * uniform() - 1;
        v = 2 * uniform() - 1;
        q = u * u + v * v;
    } while (q >= 1 || q == 0);
    return u * sqrt(-2 * log(q) / q);
}

int main(int argc, char **argv) {
    if (argc != 6) {
        fprintf(stderr, "usage: %s ALPHA MASS_RATIO INERTIA DENSITY COLLISIONS\n", argv[0]);
        return 2;
    }
    const double alpha = atof(argv[1]), m = atof(argv[2]), inertia = atof(argv[3]), n = atof(argv[4]);
    const long collisions = atol(argv[5]);
    const double M = 1, L = 1, T = 1;
    const double sd = sqrt(T / m), mean_abs_y = sd * sqrt(2 / M_PI), inv_mass = 1 / m + 1 / M;

    double vx = normal(), vy = normal(), omega = normal() * sqrt(1 / inertia), theta = 0;
    double kinetic_T = 0, kinetic_R = 0, time_total = 0;
    long k = 0, candidates = 0;
    const clock_t start = clock();
    while (k < collisions + BURN_IN) {
        const double B = sqrt(vx * vx + vy * vy) + fabs(omega) * L / 2;
        const double dt = -log(uniform()) / (n * L * (B + mean_abs_y));
        candidates++;
        if (k >= BURN_IN) {  /* time averages over the free flight just ended */
            kinetic_T += 0.5 * M * (vx * vx + vy * vy) * dt;
            kinetic_R += 0.5 * inertia * omega * omega * dt;
            time_total += dt;
        }
        theta += omega * dt;
        const double lambda = L * (uniform() - 0.5);
        double y;
        if (uniform() * (B + mean_abs_y) < B) {
            y = sd * normal();
        } else {
            y = sd * sqrt(-2 * log(uniform()));
            if (uniform() < 0.5) y = -y;
        }
        const double ux = -sin(theta), uy = cos(theta);
        const double g = vx * ux + vy * uy + lambda * omega - y;
        if (uniform() * (B + fabs(y)) < fabs(g)) {
            const double J = -(1 + alpha) * g / (inv_mass + lambda * lambda / inertia);
            vx += J * ux / M;
            vy += J * uy / M;
            omega += lambda * J / inertia;
            k++;
        }
    }
    const double seconds = (double)(clock() - start) / CLOCKS_PER_SEC;
    printf("gT=%.5f gR=%.5f  %.2f Mcoll/s cand/coll=%.2f\n", kinetic_T / time_total,
           2 * kinetic_R / time_total, collisions / seconds / 1e6, (double)candidates / k);
    return 0;
}
