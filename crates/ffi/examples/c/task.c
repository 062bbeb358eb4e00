/* The task-space controller from C: a 7-joint arm (any arm: the robot hands the controller its
 * own model every sample, as libfranka's Model or a URDF library does), the hybrid at n = 0.6
 * from an arm scenario, pressing on an inclined surface along its normal.
 *
 * The robot here is synthetic (no physics): its joints move sinusoidally about the posture,
 * its Jacobian and positive definite mass matrix depend on q, the tool is 1 to 5 mm into a
 * 1300 N/m surface. Each sample it fills an impadm_robot_state, calls impadm_task_update and
 * the drive's torque at t_k (impadm_task_servo_torque: the held effort, or the joint servo of
 * the set-point), and prints every tenth sample: k, t, the command's kind and weight, the 7
 * torques. tests/examples.rs replays the same state in Rust and checks every printed torque.
 *
 * Build (from the repository root, after `cargo build --release -p impadm-ffi`):
 *   cc -std=c11 -O2 -Icrates/ffi/include crates/ffi/examples/c/task.c \
 *      target/release/libimpadm_ffi.a -lpthread -ldl -lm -o task
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "impadm.h"

#define N 7

static void check(const char *what, impadm_status s) {
    if (s == IMPADM_OK) return;
    char msg[512];
    impadm_last_error_message(msg, sizeof msg);
    fprintf(stderr, "%s failed: %s: %s\n", what, impadm_status_name(s), msg);
    exit(1);
}

static const char *SCENARIO =
    "plant = \"arm\"\n"
    "[environment]\n"
    "stiffness = 1300\n"
    "[controller]\n"
    "kind = \"hybrid\"\n"
    "duty = 0.6\n"
    "[command]\n"
    "kind = \"step\"\n"
    "amplitude = 0.002\n";

static const double REST[N] = {0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8};

/* What the robot provides at sample k (t = k ms); fills the wrench on the tool too. */
static void robot(long k, impadm_robot_state *s, double wrench[6]) {
    const double t = (double)k * 1e-3;
    const double c = cos(0.4), sn = sin(0.4);
    memset(s, 0, sizeof *s);
    for (int j = 0; j < N; ++j) {
        s->q[j] = REST[j] + 0.05 * sin(3.0 * t + (double)j);
        s->dq[j] = 0.15 * cos(3.0 * t + (double)j);
    }
    /* J (6 x 7, row-major, row stride N): J(r, c) = jacobian[r * N + c]. */
    for (int r = 0; r < 6; ++r)
        for (int col = 0; col < N; ++col)
            s->jacobian[r * N + col] =
                0.5 * sin(1.0 + 1.7 * (double)r + 2.3 * (double)col + 0.9 * (double)(r * col) + 0.1 * s->q[col]);
    /* M = A A^T + 0.3 I (row-major, packed N x N). */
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
    /* The tool points down (R = diag(1, -1, -1)), `depth` into the surface along n. */
    const double n[3] = {sn, 0.0, -c};
    const double depth = 0.003 + 0.002 * sin(2.0 * t);
    const double p0[3] = {0.5, 0.0, 0.4};
    for (int i = 0; i < 3; ++i) s->position[i] = p0[i] + n[i] * depth;
    s->rotation[0] = 1.0;
    s->rotation[4] = -1.0;
    s->rotation[8] = -1.0;
    for (int i = 0; i < 3; ++i) {
        wrench[i] = -n[i] * (1300.0 * depth); /* the surface pushes back */
        wrench[3 + i] = 0.0;
    }
}

int main(void) {
    impadm_task_params p;
    check("impadm_task_params_default", impadm_task_params_default(N, &p));
    /* The task frame's columns: n = (sin 0.4, 0, -cos 0.4) into the surface, then two tangents. */
    const double c = cos(0.4), sn = sin(0.4);
    const double frame[9] = {sn, c, 0.0, 0.0, 0.0, -1.0, -c, sn, 0.0};
    const double tool_down[9] = {1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0};
    memcpy(p.frame, frame, sizeof frame);
    memcpy(p.contact_rotation, tool_down, sizeof tool_down);
    p.contact[0] = 0.5;
    p.contact[2] = 0.4;
    for (int j = 0; j < N; ++j) {
        p.kp[j] = 1e4; /* the drive's joint servo: what impadm_task_servo_torque runs */
        p.kv[j] = 100.0;
        p.posture_rest[j] = REST[j];
    }
    p.feature_axes[3] = 0.0; /* features along x and z */
    p.feature_axes[4] = 0.0;
    p.feature_axes[5] = 1.0;

    /* A bad parameter is refused, naming the field. */
    impadm_task_params bad = p;
    bad.joints = 9;
    impadm_task_controller *h = NULL;
    impadm_status s = impadm_task_controller_new_from_scenario(SCENARIO, NULL, &bad, &h);
    char msg[256];
    impadm_last_error_message(msg, sizeof msg);
    printf("joints = 9: %s (%s)\n", impadm_status_name(s), msg);

    check("impadm_task_controller_new_from_scenario",
          impadm_task_controller_new_from_scenario(SCENARIO, NULL, &p, &h));
    double T;
    check("impadm_task_controller_sample_period", impadm_task_controller_sample_period(h, &T));
    for (long k = 0; k < 100; ++k) {
        impadm_robot_state st;
        double wrench[6];
        robot(k, &st, wrench);
        impadm_task_command cmd;
        check("impadm_task_update",
              impadm_task_update(h, (double)k * T, &st, wrench, NULL, &cmd));
        /* The drive's torque at t_k (elapsed 0); a torque-only drive calls this at its own rate
         * between samples with the measured q, dq and c + g. */
        double bias[N], tau[N];
        for (int j = 0; j < N; ++j) bias[j] = st.coriolis[j] + st.gravity[j];
        check("impadm_task_servo_torque",
              impadm_task_servo_torque(h, &cmd, 0.0, st.q, st.dq, bias, tau));
        if (k % 10 == 0) {
            printf("sample %ld %.3f %d %.3f", k, (double)k * T, (int)cmd.kind, cmd.weight);
            for (int j = 0; j < N; ++j) printf(" %.17g", tau[j]);
            printf("\n");
        }
    }
    impadm_task_controller_free(h);
    return 0;
}
