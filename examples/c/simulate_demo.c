/* Simulate N samples for a seed in each frame and print them as the
 * project's CSV schema: the C path that tests compare with Python's.
 * usage: simulate_demo N SEED [ned|android|win8] [euler|uniform] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ecompass/sim.h"

int main(int argc, char **argv)
{
    const ec_sim_config cfg = EC_SIM_CONFIG_DEFAULT;
    const long n = argc > 1 ? strtol(argv[1], NULL, 10) : 5;
    const unsigned long long seed = argc > 2 ? strtoull(argv[2], NULL, 10) : 1u;
    const char *fname = argc > 3 ? argv[3] : "ned";
    const ec_orient_mode mode =
        (argc > 4 && strcmp(argv[4], "uniform") == 0) ? EC_ORIENT_UNIFORM : EC_ORIENT_EULER;
    const ec_frame frame = strcmp(fname, "android") == 0 ? EC_FRAME_ANDROID
                           : strcmp(fname, "win8") == 0  ? EC_FRAME_WIN8
                                                         : EC_FRAME_NED;
    ec_sim_rng rng;
    long i;
    ec_sim_rng_seed(&rng, (uint64_t)seed);
    puts("roll_deg,pitch_deg,yaw_deg,heading_deg,accel_x_g,accel_y_g,accel_z_g,"
         "mag_x_ut,mag_y_ut,mag_z_ut,accel_x_counts,accel_y_counts,accel_z_counts,"
         "mag_x_counts,mag_y_counts,mag_z_counts,saturated");
    for (i = 0; i < n; ++i) {
        ec_sim_reading r;
        const ec_status st = ec_sim_random_sample(frame, &cfg, mode, &rng, &r);
        if (st != EC_OK) {
            fprintf(stderr, "simulate_demo: %s\n", ec_status_str(st));
            return 2;
        }
        printf("%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%d,%d,%d,%d,%d,%d\n",
               (double)r.roll_deg, (double)r.pitch_deg, (double)r.yaw_deg,
               (double)r.heading_deg, (double)r.accel_g[0], (double)r.accel_g[1],
               (double)r.accel_g[2], (double)r.mag_ut[0], (double)r.mag_ut[1],
               (double)r.mag_ut[2], r.accel_counts[0], r.accel_counts[1],
               r.accel_counts[2], r.mag_counts[0], r.mag_counts[1], r.mag_counts[2],
               r.saturated);
    }
    return 0;
}
