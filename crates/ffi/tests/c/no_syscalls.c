/* The real-time contract's "no system call" part, enforced by the kernel: every handle is created
 * first, then the thread enters seccomp's strict mode, in which any system call other than read,
 * write, _exit and sigreturn kills the process with SIGKILL (an allocation's mmap/brk, a
 * contended lock's futex, a file, a clock that is not the vDSO, a sleep). Then it runs
 * SAMPLES updates on every handle, with inputs that cross several switching periods, then resets
 * it, and reports. A handle with safety guards on (a scenario's [safety]) is updated through the
 * stamped calls, retargeted at a quarter of the run and given a NaN force at the half (a fault
 * that recovers by itself, with recover_after), and its fault is queried at every sample; it
 * must report one fault and one recovery. It
 * with write(2) and exits with the raw exit system call.
 *
 * Usage: no_syscalls SAMPLES SCENARIO_FILE...   (tests/no_syscalls.rs builds and runs it)
 * Exit: 0 and "ok" when every update succeeded; 1 on an error status; 3 when seccomp is not
 * available (the test then says it could not check); killed by SIGKILL on a system call.
 */
#define _GNU_SOURCE
#include <linux/seccomp.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "impadm.h"

#define MAX_HANDLES 64

static char *slurp(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (fread(s, 1, (size_t)n, f) != (size_t)n) return NULL;
    s[n] = 0;
    fclose(f);
    return s;
}

static void say(const char *s) {
    if (write(1, s, strlen(s)) < 0) { /* nothing to do */ }
}

static _Noreturn void quit(int code) {
    syscall(SYS_exit, code); /* exit_group is not allowed in strict mode */
    for (;;) {}
}

int main(int argc, char **argv) {
    if (argc < 3) return 2;
    const long samples = strtol(argv[1], NULL, 10);
    impadm_controller *h[MAX_HANDLES];
    impadm_plant plant[MAX_HANDLES];
    int guarded[MAX_HANDLES];
    int n = 0;
    for (int i = 2; i < argc && n < MAX_HANDLES; ++i, ++n) {
        char *text = slurp(argv[i]);
        if (!text || impadm_controller_new_from_scenario(text, NULL, &h[n]) != IMPADM_OK) {
            char msg[512];
            impadm_last_error_message(msg, sizeof msg);
            fprintf(stderr, "%s: %s\n", argv[i], msg);
            return 1;
        }
        free(text);
        impadm_controller_plant(h[n], &plant[n]);
        impadm_safety_params sp;
        impadm_controller_safety(h[n], &sp);
        guarded[n] = sp.effort_limit > 0.0 && sp.recover_after > 0.0;
    }
    fflush(stdout);
    fflush(stderr);
    /* The math library's first calls may resolve symbols lazily: warm everything up once. */
    volatile double warm = sin(0.1) + cos(0.1) + exp(-0.1) + sqrt(2.0) + atan2(1.0, 2.0) + acos(0.5);
    (void)warm;

    if (prctl(PR_SET_SECCOMP, SECCOMP_MODE_STRICT) != 0) return 3;
#ifdef PROBE_SYSCALL
    syscall(SYS_getpid); /* the test's check that the kernel really enforces the mode */
#endif

    double acc = 0.0;
    for (int j = 0; j < n; ++j) {
        for (long k = 0; k < samples; ++k) {
            const double t = (double)k * 1e-3;
            const double s = sin(6.0 * t), c = cos(6.0 * t);
            impadm_status st;
            const int glitch = guarded[j] && k == samples / 2;
            if (guarded[j] && k == samples / 4) {
                const double nt[3] = {1.0, 30.0, 150.0};
                st = plant[j] == IMPADM_PLANT_MASS ? impadm_mass_retarget(h[j], 0.8, 20.0, 150.0)
                                                   : impadm_arm_retarget(h[j], nt, nt);
                if (st != IMPADM_OK) quit(1);
            }
            if (plant[j] == IMPADM_PLANT_MASS) {
                impadm_mass_command cmd;
                const double x = 0.01 * s;
                const double f = glitch ? NAN : -1300.0 * x;
                st = guarded[j] ? impadm_mass_update_stamped(h[j], t, x, 0.06 * c, f, t, NULL, &cmd)
                                : impadm_mass_update(h[j], t, x, 0.06 * c, f, NULL, &cmd);
                acc += cmd.effort + cmd.setpoint;
            } else if (guarded[j]) {
                const double q[2] = {1.5707963267948966 + 0.01 * s, -2.0943951023931957 + 0.01 * c};
                const double qd[2] = {0.06 * c, -0.06 * s};
                const double f[2] = {glitch ? NAN : -5.0 - 5.0 * s, 5.0 + 5.0 * s};
                impadm_arm_command cmd;
                st = impadm_arm_update_stamped(h[j], t, q, qd, f, t, NULL, &cmd);
                acc += cmd.effort[0] + cmd.setpoint[1];
            } else {
                /* Near the nominal configuration (90°, −120°), pressing on the wall. */
                const double q[2] = {1.5707963267948966 + 0.01 * s, -2.0943951023931957 + 0.01 * c};
                const double qd[2] = {0.06 * c, -0.06 * s};
                const double f[2] = {-5.0 - 5.0 * s, 5.0 + 5.0 * s};
                impadm_arm_command cmd;
                st = impadm_arm_update(h[j], t, q, qd, f, NULL, &cmd);
                acc += cmd.effort[0] + cmd.setpoint[1];
            }
            double duty;
            impadm_controller_duty(h[j], &duty);
            acc += duty;
            if (st != IMPADM_OK) {
                say("an update failed\n");
                quit(1);
            }
            if (guarded[j]) {
                impadm_safety_fault fault;
                if (impadm_controller_fault(h[j], &fault) != IMPADM_OK) quit(1);
                if (glitch && !(fault.active && fault.kind == IMPADM_FAULT_FORCE)) {
                    say("the NaN force did not latch a force fault\n");
                    quit(1);
                }
            }
        }
        if (guarded[j]) {
            impadm_guard_activity a;
            impadm_controller_guard_activity(h[j], &a);
            if (a.faults != 1 || a.recoveries != 1) {
                say("a guarded handle did not report one fault and one recovery\n");
                quit(1);
            }
        }
        if (impadm_controller_reset(h[j]) != IMPADM_OK) quit(1);
    }
    say(isfinite(acc) ? "ok\n" : "non-finite commands\n");
    quit(isfinite(acc) ? 0 : 1);
}
