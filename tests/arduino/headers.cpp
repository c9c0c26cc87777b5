/* Every public header of the C core, and the Arduino library's umbrella
 * header, included from C++ (after Arduino.h, as in a sketch): the checks
 * compile this with -Wall -Wextra -Wpedantic -Werror, so a header that is
 * not C++-includable (no extern "C", C-only syntax, a clash with the core's
 * macros) fails the build; the references below fail to link if a
 * declaration lost its C linkage. */
#include <Arduino.h>
#include <ecompass.h>
#include <ecompass/compat.h>

extern "C" ec_status headers_cpp_probe(void);

ec_status headers_cpp_probe(void)
{
    ec_online_config cfg = EC_ONLINE_CONFIG_DEFAULT;
    uint8_t packet[EC_MOTIONCAL_PACKET_BYTES] = {0};
    ec_motioncal_cal cal;
    (void)cfg;
    (void)ec_motioncal_crc16(packet, sizeof packet);
    return ec_motioncal_decode(packet, &cal);
}
