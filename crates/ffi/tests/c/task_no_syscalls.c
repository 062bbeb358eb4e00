/* The real-time contract's "no system call" for the task-space controller (impadm_task_*), as
 * no_syscalls.c for the 1-DOF and arm handles: every 7-joint task handle is created first (one
 * per arm scenario file given), then the thread enters seccomp's strict mode (any system call
 * but read, write, _exit and sigreturn kills the process) and runs SAMPLES updates on each with
 * a synthetic robot state, the drive's servo torque and the queries, then resets it. A handle
 * with guards on gets a NaN wrench at the half (a fault that must latch).
 *
 * Usage: task_no_syscalls SAMPLES SCENARIO_FILE...   (tests/no_syscalls.rs builds and runs it)
 * Exit: 0 and "ok"; 1 on an error status; 3 when seccomp is not available; SIGKILL on a call.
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
#define N 7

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
    syscall(SYS_exit, code);
    for (;;) {}
}

static const double REST[N] = {0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8};

/* examples/c/task.c's synthetic robot. */
static void robot(long k, impadm_robot_state *s, double wrench[6]) {
    const double t = (double)k * 1e-3;
    const double c = cos(0.4), sn = sin(0.4);
    memset(s, 0, sizeof *s);
    for (int j = 0; j < N; ++j) {
        s->q[j] = REST[j] + 0.05 * sin(3.0 * t + (double)j);
        s->dq[j] = 0.15 * cos(3.0 * t + (double)j);
    }
    for (int r = 0; r < 6; ++r)
        for (int col = 0; col < N; ++col)
            s->jacobian[r * N + col] =
                0.5 * sin(1.0 + 1.7 * (double)r + 2.3 * (double)col + 0.9 * (double)(r * col) + 0.1 * s->q[col]);
    double a[N][N];
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j)
            a[i][j] = 0.4 * cos(0.7 * (double)i + 1.3 * (double)j + 0.05 * s->q[j]);
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) {
            double m = 0.0;
            for (int l = 0; l < N; ++l) m += a[i][l] * a[j][l];
            s->mass_matrix[i * N + j] = m + (i == j ? 0.3 : 0.0);
        }
    for (int j = 0; j < N; ++j) {
        s->coriolis[j] = s->dq[j] * 0.1;
        s->gravity[j] = 5.0 * sin(s->q[j]);
    }
    const double n[3] = {sn, 0.0, -c};
    const double depth = 0.003 + 0.002 * sin(2.0 * t);
    const double p0[3] = {0.5, 0.0, 0.4};
    for (int i = 0; i < 3; ++i) s->position[i] = p0[i] + n[i] * depth;
    s->rotation[0] = 1.0;
    s->rotation[4] = -1.0;
    s->rotation[8] = -1.0;
    for (int i = 0; i < 3; ++i) {
        wrench[i] = -n[i] * (1300.0 * depth);
        wrench[3 + i] = 0.0;
    }
}

int main(int argc, char **argv) {
    if (argc < 3) return 2;
    const long samples = strtol(argv[1], NULL, 10);
    impadm_task_params p;
    if (impadm_task_params_default(N, &p) != IMPADM_OK) return 1;
    const double c = cos(0.4), sn = sin(0.4);
    const double frame[9] = {sn, c, 0.0, 0.0, 0.0, -1.0, -c, sn, 0.0};
    const double tool_down[9] = {1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0};
    memcpy(p.frame, frame, sizeof frame);
    memcpy(p.contact_rotation, tool_down, sizeof tool_down);
    p.contact[0] = 0.5;
    p.contact[2] = 0.4;
    for (int j = 0; j < N; ++j) {
        p.kp[j] = 1e4;
        p.kv[j] = 100.0;
        p.posture_rest[j] = REST[j];
    }
    impadm_task_controller *h[MAX_HANDLES];
    int guarded[MAX_HANDLES];
    int n = 0;
    for (int i = 2; i < argc && n < MAX_HANDLES; ++i, ++n) {
        char *text = slurp(argv[i]);
        if (!text || impadm_task_controller_new_from_scenario(text, NULL, &p, &h[n]) != IMPADM_OK) {
            char msg[512];
            impadm_last_error_message(msg, sizeof msg);
            fprintf(stderr, "%s: %s\n", argv[i], msg);
            return 1;
        }
        free(text);
        impadm_safety_params sp;
        impadm_task_controller_safety(h[n], &sp);
        guarded[n] = sp.effort_limit > 0.0;
    }
    fflush(stdout);
    fflush(stderr);
    volatile double warm = sin(0.1) + cos(0.1) + exp(-0.1) + sqrt(2.0) + atan2(1.0, 2.0) + acos(0.5);
    (void)warm;

    if (prctl(PR_SET_SECCOMP, SECCOMP_MODE_STRICT) != 0) return 3;
#ifdef PROBE_SYSCALL
    syscall(SYS_getpid);
#endif

    double acc = 0.0;
    for (int j = 0; j < n; ++j) {
        for (long k = 0; k < samples; ++k) {
            const double t = (double)k * 1e-3;
            impadm_robot_state st;
            double wrench[6];
            robot(k, &st, wrench);
            const int glitch = guarded[j] && k == samples / 2;
            if (glitch) wrench[0] = NAN;
            impadm_task_command cmd;
            impadm_status s = impadm_task_update_stamped(h[j], t, &st, wrench, t, NULL, &cmd);
            if (s != IMPADM_OK) {
                say("an update failed\n");
                quit(1);
            }
            double bias[N], tau[N];
            for (int i = 0; i < N; ++i) bias[i] = st.coriolis[i] + st.gravity[i];
            if (impadm_task_servo_torque(h[j], &cmd, 0.0, st.q, st.dq, bias, tau) != IMPADM_OK) quit(1);
            double duty;
            impadm_phase phase;
            impadm_task_controller_duty(h[j], &duty);
            impadm_task_controller_phase(h[j], &phase);
            acc += tau[0] + tau[6] + duty + (double)phase;
            if (guarded[j]) {
                impadm_safety_fault fault;
                if (impadm_task_controller_fault(h[j], &fault) != IMPADM_OK) quit(1);
                if (glitch && !(fault.active && fault.kind == IMPADM_FAULT_FORCE)) {
                    say("the NaN wrench did not latch a force fault\n");
                    quit(1);
                }
                if (k == samples / 2 + 1 && impadm_task_controller_clear_fault(h[j]) != IMPADM_OK)
                    quit(1);
            }
        }
        if (impadm_task_controller_reset(h[j]) != IMPADM_OK) quit(1);
    }
    say(isfinite(acc) ? "ok\n" : "non-finite commands\n");
    quit(isfinite(acc) ? 0 : 1);
}
