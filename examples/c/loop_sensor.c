/* A controller loop in C over flexkin's closed-loop sensor.
 *
 *   cc loop_sensor.c -I ../../crates/flexkin-ffi/include ../../target/debug/libflexkin_ffi.a \
 *      -lm -lpthread -ldl -o loop_sensor
 *   ./loop_sensor BASE_RADIUS UPPER_ARM LOWER_ARM PLATFORM_RADIUS ARRANGEMENT MODES < readings.csv
 *
 * readings.csv: a header line, then per sample 36 numbers — the readings, their rates and their
 * accelerations, each as motor[3], platform[3], elbow[3], tip_slope[3] (rad, rad/s, rad/s²).
 * Prints per sample: sample status, the three tip deflections (m), their rates (m/s) and the
 * TCP (m, world frame), with 17 significant digits. Exits 1 with the library's message on an
 * error it cannot hold through (a failure before the first good cycle). */
#include <stdio.h>
#include <stdlib.h>

#include "flexkin.h"

static const double TAU = 6.283185307179586; /* 2π, the f64 nearest */

static int read_block(FlexkinReadings *r) {
    double *fields[4] = {r->motor, r->platform, r->elbow, r->tip_slope};
    for (int f = 0; f < 4; f++)
        for (int i = 0; i < 3; i++)
            if (scanf(" %lf ,", &fields[f][i]) != 1) return 0;
    return 1;
}

static void fail(const char *what, FlexkinStatus s) {
    char msg[512];
    flexkin_last_error_message(msg, sizeof msg);
    fprintf(stderr, "%s: %s (%d): %s\n", what, flexkin_status_message(s), s, msg);
    exit(1);
}

int main(int argc, char **argv) {
    if (argc != 7) {
        fprintf(stderr, "usage: %s BASE_RADIUS UPPER_ARM LOWER_ARM PLATFORM_RADIUS ARRANGEMENT MODES < readings.csv\n", argv[0]);
        return 2;
    }
    FlexkinDeltaParams p = {
        .base_radius = atof(argv[1]),
        .upper_arm_length = atof(argv[2]),
        .lower_arm_length = atof(argv[3]),
        .platform_radius = atof(argv[4]),
        /* 2π/3 and 4π/3 evaluated as the Rust side does (TAU / 3, 2 TAU / 3), bit for bit. */
        .arm_angles = {0.0, TAU / 3.0, 2.0 * TAU / 3.0},
    };
    FlexkinLoopSensor *sensor = NULL;
    FlexkinStatus s = flexkin_loop_sensor_new(&p, (uint32_t)atoi(argv[5]), (uint32_t)atoi(argv[6]), &sensor);
    if (s != FLEXKIN_STATUS_OK) fail("flexkin_loop_sensor_new", s);

    int c;
    while ((c = getchar()) != EOF && c != '\n') {} /* header */
    FlexkinReadings value, rate, acc;
    FlexkinLoopOutput out;
    while (read_block(&value) && read_block(&rate) && read_block(&acc)) {
        s = flexkin_loop_sensor_cycle(sensor, &value, &rate, &acc, &out);
        if (s != FLEXKIN_STATUS_OK) fail("flexkin_loop_sensor_cycle", s);
        printf("%d", out.sample_status);
        for (int i = 0; i < 3; i++) printf(",%.17g", out.deflection[i]);
        for (int i = 0; i < 3; i++) printf(",%.17g", out.deflection_rate[i]);
        for (int i = 0; i < 3; i++) printf(",%.17g", out.tcp[i]);
        printf("\n");
    }
    flexkin_loop_sensor_free(sensor);
    return 0;
}
