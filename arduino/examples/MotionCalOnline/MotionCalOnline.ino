/* MotionCalOnline: a board that speaks MotionCal's serial protocol and
 * calibrates its magnetometer with ecompass's online engine.
 *
 * - Prints MotionCal's "Raw:ax,ay,az,gx,gy,gz,mx,my,mz" lines (int16 counts
 *   at MotionCal's scales: 8192 counts/g, 16 counts per deg/s, 10 counts/uT)
 *   at 50 Hz, so MotionCal (or `ecompass calibrate --live`) can fit a
 *   calibration from them.
 * - Receives the 68-byte calibration packet MotionCal sends ("Send Cal";
 *   `ecompass calibrate --live --send motioncal`), decodes it with the core
 *   (ec_motioncal_decode), makes it the online engine's calibration
 *   (ec_online_adopt_motioncal) and echoes what it holds as "Cal1:"/"Cal2:"
 *   lines, which MotionCal compares with what it sent.
 * - Feeds every sample to the online engine, which also calibrates by
 *   itself while the board is turned; an accepted calibration of its own
 *   replaces a received one. Once a second it prints a line
 *   "# heading ... deg" with the current calibration (MotionCal and ecompass
 *   ignore lines other than Raw: and Cal1:/Cal2:).
 *
 * read_sensors() below is a stand-in: it returns a board lying flat,
 * pointing north, in the NED frame. Replace it with your sensors' driver
 * (docs/arduino.md), in g, deg/s and uT, in the axes of the frame below.
 *
 * Memory: the engine and its sample storage are this sketch's statics,
 * about 3.6 KB + 11 KB for 256 samples; the library itself has no globals
 * and uses no heap. */
#include <ecompass.h>

static const ec_frame FRAME = EC_FRAME_NED;
static const unsigned long PERIOD_MS = 20; /* 50 Hz */
#define CAPACITY 256u

static ec_online engine;
static float storage[EC_ONLINE_STORAGE_BYTES(CAPACITY) / sizeof(float)];
static uint8_t rx[EC_MOTIONCAL_PACKET_BYTES]; /* a packet being received */
static size_t rx_len;
static bool engine_ok;
static unsigned long next_ms, next_heading_ms;

/* Stand-in sensors: flat, face up, pointing north in NED (gravity-positive:
 * +1 g on z; the field B (cos d, 0, sin d) with B = 50 uT, dip d = 60 deg).
 * With real sensors, e.g. Adafruit_Sensor's getEvent(): acceleration in
 * m/s^2 / 9.80665 gives g, gyro rad/s * 57.29578 gives deg/s, magnetic is
 * uT already; remap the axes into the frame (ecompass/hal.h, docs/hal.md).
 * Return false when a reading failed. */
static bool read_sensors(float accel_g[3], float gyro_dps[3], float mag_ut[3])
{
    accel_g[0] = 0.0f, accel_g[1] = 0.0f, accel_g[2] = 1.0f;
    gyro_dps[0] = 0.0f, gyro_dps[1] = 0.0f, gyro_dps[2] = 0.0f;
    mag_ut[0] = 25.0f, mag_ut[1] = 0.0f, mag_ut[2] = 43.3f;
    return true;
}

static void print_values(const char *tag, const float *v, int n, int digits)
{
    Serial.print(tag);
    for (int i = 0; i < n; ++i) {
        if (i) Serial.print(',');
        Serial.print(v[i], digits);
    }
    Serial.println();
}

/* "Cal1:" (accelerometer and gyroscope offsets, which this sketch does not
 * apply: 0; V; B) and "Cal2:" (W^-1 row by row): what the engine holds. */
static void print_calibration(void)
{
    ec_magcal_result cur;
    if (ec_online_calibration(&engine, &cur, NULL) != EC_OK) return;
    float cal1[10] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, cur.hard_iron_ut.x,
                      cur.hard_iron_ut.y, cur.hard_iron_ut.z, cur.field_ut};
    float cal2[9];
    for (int k = 0; k < 9; ++k) cal2[k] = cur.inv_soft_iron.m[k / 3][k % 3];
    print_values("Cal1:", cal1, 10, 4);
    print_values("Cal2:", cal2, 9, 5);
}

/* A whole packet is in rx: adopt it, or say why not and resynchronise on
 * the next signature inside it (a packet may start after line noise). */
static void take_packet(void)
{
    ec_motioncal_cal cal;
    const char *why;
    const ec_status st = ec_motioncal_decode(rx, &cal);
    if (st == EC_OK) {
        if (ec_online_adopt_motioncal(&engine, &cal) == EC_OK) {
            rx_len = 0;
            print_calibration();
            return;
        }
        why = "outside the engine's bounds (docs/online.md)";
    } else {
        why = st == EC_ERR_NONFINITE ? "NaN or infinity in it" : "CRC mismatch";
    }
    Serial.print("# calibration packet refused: ");
    Serial.println(why);
    size_t k = 1;
    while (k < rx_len && !(rx[k] == 117u && (k + 1 == rx_len || rx[k + 1] == 84u))) ++k;
    for (size_t i = k; i < rx_len; ++i) rx[i - k] = rx[i];
    rx_len -= k;
}

static void receive(void)
{
    while (Serial.available() > 0) {
        const int c = Serial.read();
        if (c < 0) break;
        const uint8_t b = (uint8_t)c;
        /* the signature 117, 84 starts a packet; anything else before it is skipped */
        if ((rx_len == 0 && b != 117u) || (rx_len == 1 && b != 84u)) {
            rx_len = b == 117u ? 1 : 0;
            continue;
        }
        rx[rx_len++] = b;
        if (rx_len == EC_MOTIONCAL_PACKET_BYTES) take_packet();
    }
}

static void print_raw(const float accel_g[3], const float gyro_dps[3], const float mag_ut[3])
{
    int16_t counts[9];
    ec_sensor_counts(accel_g, 1, 8192.0f, counts, NULL);
    ec_sensor_counts(gyro_dps, 1, 16.0f, counts + 3, NULL);
    ec_sensor_counts(mag_ut, 1, 10.0f, counts + 6, NULL);
    Serial.print("Raw:");
    for (int i = 0; i < 9; ++i) {
        if (i) Serial.print(',');
        Serial.print((int)counts[i]);
    }
    Serial.println();
}

static void print_heading(const float accel_g[3], const float mag_ut[3])
{
    ec_vec3 a = {accel_g[0], accel_g[1], accel_g[2]};
    ec_vec3 m = {mag_ut[0], mag_ut[1], mag_ut[2]};
    ec_calibration cal;
    ec_magcal_result cur;
    ec_online_state state;
    float heading_deg;
    const bool have_cal = ec_online_calibration(&engine, &cur, NULL) == EC_OK;
    ec_online_get_state(&engine, &state);
    if (have_cal) {
        cal.hard_iron_ut = cur.hard_iron_ut;
        cal.inv_soft_iron = cur.inv_soft_iron;
    }
    const ec_compass_status st =
        ec_compass_heading(FRAME, a, m, have_cal ? &cal : NULL, &heading_deg);
    Serial.print("# heading ");
    if (st == EC_COMPASS_OK) {
        Serial.print(heading_deg, 1);
        Serial.print(" deg, ");
    } else {
        Serial.print(ec_compass_status_str(st));
        Serial.print(", ");
    }
    if (!have_cal) {
        Serial.println("uncalibrated");
    } else {
        Serial.print((int)cur.model);
        Serial.println(state.stale ? "-element calibration, stale" : "-element calibration");
    }
}

void setup()
{
    Serial.begin(115200);
    ec_online_config cfg = EC_ONLINE_CONFIG_DEFAULT;
    cfg.capacity = CAPACITY;
    cfg.update_rate_hz = 1000.0f / (float)PERIOD_MS;
    engine_ok = ec_online_init(&engine, &cfg, storage, sizeof storage) == EC_OK;
    if (!engine_ok) Serial.println("# ecompass: online engine not initialised");
    next_ms = next_heading_ms = millis();
}

void loop()
{
    receive();
    const unsigned long now = millis();
    if ((long)(now - next_ms) < 0) return;
    next_ms += PERIOD_MS;
    float accel_g[3], gyro_dps[3], mag_ut[3];
    if (!read_sensors(accel_g, gyro_dps, mag_ut)) return;
    print_raw(accel_g, gyro_dps, mag_ut);
    if (!engine_ok) return;
    ec_online_event ev = EC_ONLINE_NONE;
    /* t_s < 0: one period (1 / update_rate_hz) after the last sample, so
     * millis() wrapping after 49 days does not matter */
    ec_online_update_accel(&engine, mag_ut, accel_g, -1.0f);
    ec_online_step(&engine, &ev);
    ec_magcal_result cur;
    if (ev == EC_ONLINE_ACCEPTED && ec_online_calibration(&engine, &cur, NULL) == EC_OK) {
        Serial.print("# ecompass: accepted a ");
        Serial.print((int)cur.model);
        Serial.println("-element calibration of its own");
    }
    if ((long)(now - next_heading_ms) >= 0) {
        next_heading_ms += 1000;
        print_heading(accel_g, mag_ut);
    }
}
