/* The impadm controller in a 1 kHz loop from C: the C twin of crates/core/examples/deploy_loop.rs.
 *
 * The "robot" is a tiny simulated 1-DOF mass against a spring (m = 1 kg, viscous 1 N s/m,
 * Coulomb 3 N, k_e = 1300 N/m), integrated here with RK4 at 0.1 ms; swap read_robot/write_robot
 * for your drive. The controller is the hybrid with a fixed duty n = 0.6 built from the nominal
 * parameters; in its admittance phase the drive runs impadm_mass_servo_force, the simulator's own
 * position servo, at every plant step.
 *
 * Build (from the repository root, after `cargo build --release -p impadm-ffi`):
 *   cc -std=c11 -O2 -Icrates/ffi/include crates/ffi/examples/c/mass_loop.c \
 *      target/release/libimpadm_ffi.a -lpthread -ldl -lm -o mass_loop
 * Run: ./mass_loop [--realtime] [--trace] [samples]
 *   --realtime  keep a 1 ms period with an absolute deadline (clock_nanosleep)
 *   --trace     print every sample: k t x v force kind effort setpoint setpoint_rate
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "impadm.h"

#define SUBSTEPS 10

typedef struct {
    double x, v; /* state */
    double t;    /* time of the next sample */
    double stiffness, mass, viscous, coulomb;
} robot;

static double sign0(double v) { return (double)(v > 0.0) - (double)(v < 0.0); }

static void die(const char *what, impadm_status s) {
    char msg[512];
    impadm_last_error_message(msg, sizeof msg);
    fprintf(stderr, "%s failed: %s: %s\n", what, impadm_status_name(s), msg);
    exit(1);
}

/* The drive's force at (t, x, v) under command c issued at t_k. */
static double drive(impadm_controller *h, const impadm_mass_command *c, double t, double t_k,
                    double x, double v) {
    if (c->kind == IMPADM_COMMAND_EFFORT) return c->effort;
    double f = 0.0;
    impadm_status s = impadm_mass_servo_force(h, t, t_k, x, v, c->setpoint, c->setpoint_rate, &f);
    if (s != IMPADM_OK) die("impadm_mass_servo_force", s);
    /* A set-point has weight 1 and effort 0; averaged control blends the two. */
    return (1.0 - c->weight) * c->effort + c->weight * f;
}

static void deriv(const robot *r, impadm_controller *h, const impadm_mass_command *c, double t,
                  double t_k, double x, double v, double *dx, double *dv) {
    double f = drive(h, c, t, t_k, x, v);
    *dx = v;
    *dv = (f - r->stiffness * x - r->viscous * v - r->coulomb * sign0(v)) / r->mass;
}

static void read_robot(const robot *r, double *x, double *v, double *force) {
    *x = r->x;
    *v = r->v;
    *force = -r->stiffness * r->x; /* an ideal force sensor */
}

/* Holds the command over one sample period T: SUBSTEPS RK4 steps of T / SUBSTEPS. */
static void write_robot(robot *r, impadm_controller *h, const impadm_mass_command *c, double T) {
    const double dt = T / SUBSTEPS, t_k = r->t;
    for (int s = 0; s < SUBSTEPS; ++s) {
        const double t = t_k + s * dt, x = r->x, v = r->v;
        double k1x, k1v, k2x, k2v, k3x, k3v, k4x, k4v;
        deriv(r, h, c, t, t_k, x, v, &k1x, &k1v);
        deriv(r, h, c, t + dt / 2, t_k, x + dt / 2 * k1x, v + dt / 2 * k1v, &k2x, &k2v);
        deriv(r, h, c, t + dt / 2, t_k, x + dt / 2 * k2x, v + dt / 2 * k2v, &k3x, &k3v);
        deriv(r, h, c, t + dt, t_k, x + dt * k3x, v + dt * k3v, &k4x, &k4v);
        r->x = x + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
        r->v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    r->t += T;
}

int main(int argc, char **argv) {
    int realtime = 0, trace = 0;
    long samples = 2000;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--realtime") == 0) realtime = 1;
        else if (strcmp(argv[i], "--trace") == 0) trace = 1;
        else samples = strtol(argv[i], NULL, 10);
    }

    impadm_mass_params p;
    impadm_status s = impadm_mass_params_nominal(&p);
    if (s != IMPADM_OK) die("impadm_mass_params_nominal", s);
    impadm_controller *h = NULL;
    s = impadm_mass_hybrid_new(&p, 0.6, &h);
    if (s != IMPADM_OK) die("impadm_mass_hybrid_new", s);
    double T = 0.0;
    impadm_controller_sample_period(h, &T);

    robot r = {.x = 0, .v = 0, .t = 0, .stiffness = 1300, .mass = 1, .viscous = 1, .coulomb = 3};
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    double worst = 0.0;
    for (long k = 0; k < samples; ++k) {
        if (realtime) {
            next.tv_nsec += 1000000L;
            if (next.tv_nsec >= 1000000000L) { next.tv_nsec -= 1000000000L; next.tv_sec += 1; }
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
        }
        const double t = (double)k * T;
        double x, v, force;
        read_robot(&r, &x, &v, &force);
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        impadm_mass_command c;
        s = impadm_mass_update(h, t, x, v, force, NULL, &c); /* NULL: the step to 0.5 m */
        clock_gettime(CLOCK_MONOTONIC, &b);
        if (s != IMPADM_OK) die("impadm_mass_update", s);
        const double us = (b.tv_sec - a.tv_sec) * 1e6 + (b.tv_nsec - a.tv_nsec) / 1e3;
        if (us > worst) worst = us;
        if (trace)
            printf("sample %ld %.17g %.17g %.17g %.17g %d %.17g %.17g %.17g\n", k, t, x, v, force,
                   (int)c.kind, c.effort, c.setpoint, c.setpoint_rate);
        write_robot(&r, h, &c, T);
    }
    double duty = 0.0;
    impadm_controller_duty(h, &duty);
    printf("final x = %.17g m (expected about K_d x_0 / (K_d + k_e) = %.6f m); duty %.2f; "
           "worst update %.1f us\n",
           r.x, p.target_stiffness * p.command_step / (p.target_stiffness + r.stiffness), duty,
           worst);

    /* The error model: a NaN measurement is refused, the controller is left as it was. */
    impadm_mass_command c;
    s = impadm_mass_update(h, samples * T, NAN, 0.0, 0.0, NULL, &c);
    char msg[256];
    impadm_last_error_message(msg, sizeof msg);
    printf("a NaN position: %s (%s)\n", impadm_status_name(s), msg);

    impadm_controller_free(h);
    return 0;
}
