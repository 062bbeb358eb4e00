/* The safety layer from C: the 1-DOF hybrid (n = 0.6, nominal parameters) against a simulated
 * spring (k_e = 1300 N/m, as mass_loop.c), with guards configured through the C API:
 *   effort_limit 45 N, stale_after 5 ms, recover_after 50 ms, retarget_time 0.1 s.
 * During the run: at sample 300 the desired stiffness is retargeted 100 -> 60 N/m (bumpless);
 * at sample 500 the force sensor returns NaN once; at sample 700 the force is 20 ms old. Each
 * glitch latches a fault (the fallback holds the impedance command on the last good force,
 * the status stays IMPADM_OK) that clears by itself after 50 ms of good samples. It prints the
 * faults, the recoveries, the guards' counters and where the robot settled;
 * tests/examples.rs checks every line.
 *
 * Build (from the repository root, after `cargo build --release -p impadm-ffi`):
 *   cc -std=c11 -O2 -Icrates/ffi/include crates/ffi/examples/c/safety.c \
 *      target/release/libimpadm_ffi.a -lpthread -ldl -lm -o safety
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "impadm.h"

#define SUBSTEPS 10

static void check(const char *what, impadm_status s) {
    if (s == IMPADM_OK) return;
    char msg[512];
    impadm_last_error_message(msg, sizeof msg);
    fprintf(stderr, "%s failed: %s: %s\n", what, impadm_status_name(s), msg);
    exit(1);
}

static const char *kind_name(impadm_fault_kind k) {
    switch (k) {
    case IMPADM_FAULT_NONE: return "none";
    case IMPADM_FAULT_KINEMATICS: return "kinematics";
    case IMPADM_FAULT_FORCE: return "force";
    case IMPADM_FAULT_REFERENCE: return "reference";
    case IMPADM_FAULT_STALE: return "stale";
    case IMPADM_FAULT_CONTROL: return "control";
    case IMPADM_FAULT_COMMAND: return "command";
    }
    return "?";
}

/* The robot: m = 1 kg, viscous 1 N s/m, Coulomb 3 N, against k_e = 1300 N/m. */
static double sign0(double v) { return (double)(v > 0.0) - (double)(v < 0.0); }

static double accel(impadm_controller *h, const impadm_mass_command *c, double t, double t_k,
                    double x, double v) {
    double f = c->effort;
    if (c->kind != IMPADM_COMMAND_EFFORT) {
        double servo = 0.0;
        check("impadm_mass_servo_force",
              impadm_mass_servo_force(h, t, t_k, x, v, c->setpoint, c->setpoint_rate, &servo));
        f = (1.0 - c->weight) * c->effort + c->weight * servo;
    }
    return f - 1300.0 * x - 1.0 * v - 3.0 * sign0(v);
}

static void hold(impadm_controller *h, const impadm_mass_command *c, double t_k, double T,
                 double *x, double *v) {
    const double dt = T / SUBSTEPS;
    for (int s = 0; s < SUBSTEPS; ++s) {
        const double t = t_k + s * dt, x0 = *x, v0 = *v;
        const double a1 = accel(h, c, t, t_k, x0, v0);
        const double a2 = accel(h, c, t + dt / 2, t_k, x0 + dt / 2 * v0, v0 + dt / 2 * a1);
        const double a3 = accel(h, c, t + dt / 2, t_k, x0 + dt / 2 * (v0 + dt / 2 * a1),
                                v0 + dt / 2 * a2);
        const double a4 = accel(h, c, t + dt, t_k, x0 + dt * (v0 + dt / 2 * a2), v0 + dt * a3);
        *x = x0 + dt / 6 * (v0 + 2 * (v0 + dt / 2 * a1) + 2 * (v0 + dt / 2 * a2) + (v0 + dt * a3));
        *v = v0 + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    }
}

int main(void) {
    impadm_mass_params p;
    check("impadm_mass_params_nominal", impadm_mass_params_nominal(&p));
    impadm_controller *h = NULL;
    check("impadm_mass_hybrid_new", impadm_mass_hybrid_new(&p, 0.6, &h));

    /* A bad value is refused, naming the field; the handle keeps its guards. */
    impadm_safety_params sp;
    check("impadm_safety_params_off", impadm_safety_params_off(&sp));
    sp.effort_limit = -1.0;
    impadm_status s = impadm_controller_set_safety(h, &sp);
    char msg[256];
    impadm_last_error_message(msg, sizeof msg);
    printf("effort_limit -1: %s (%s)\n", impadm_status_name(s), msg);

    sp.effort_limit = 45.0;
    sp.stale_after = 0.005;
    sp.recover_after = 0.05;
    sp.retarget_time = 0.1;
    check("impadm_controller_set_safety", impadm_controller_set_safety(h, &sp));

    double T = 0.0;
    impadm_controller_sample_period(h, &T);
    double x = 0.0, v = 0.0;
    int latched = 0;
    for (long k = 0; k < 2000; ++k) {
        const double t = (double)k * T;
        if (k == 300) check("impadm_mass_retarget", impadm_mass_retarget(h, 0.8, 9.7, 60.0));
        double force = -1300.0 * x, force_time = t;
        if (k == 500) force = NAN;          /* a sensor glitch */
        if (k == 700) force_time = t - 0.02; /* a stale sample */
        impadm_mass_command c;
        check("impadm_mass_update_stamped",
              impadm_mass_update_stamped(h, t, x, v, force, force_time, NULL, &c));
        impadm_safety_fault f;
        check("impadm_controller_fault", impadm_controller_fault(h, &f));
        if (f.active && !latched)
            printf("sample %ld: fault %s at t = %.3f s (age %.4f s), fallback effort %.3f N "
                   "(finite %d)\n",
                   k, kind_name(f.kind), f.time, f.age, c.effort, isfinite(c.effort) ? 1 : 0);
        if (!f.active && latched) printf("sample %ld: recovered\n", k);
        latched = f.active;
        hold(h, &c, t, T, &x, &v);
    }
    impadm_guard_activity a;
    check("impadm_controller_guard_activity", impadm_controller_guard_activity(h, &a));
    printf("activity: saturated %" PRIu64 " rate_limited %" PRIu64 " faults %" PRIu64
           " fallback %" PRIu64 " recoveries %" PRIu64 "\n",
           a.saturated, a.rate_limited, a.faults, a.fallback, a.recoveries);
    printf("final x = %.6f m (K_d = 60 N/m settles at K_d x_0 / (K_d + k_e) = %.6f m)\n", x,
           60.0 * p.command_step / (60.0 + 1300.0));
    impadm_controller_free(h);
    return 0;
}
