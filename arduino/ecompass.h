/* ecompass for Arduino: the firmware-facing headers of the C core. Arduino
 * finds a library by a header at the top of its src/, so a sketch includes
 * this one first; after it, <ecompass/xxx.h> resolve too. ecompass/compat.h
 * (the note's own API, with global names such as NED) is left out: include
 * it yourself where you need it. */
#ifndef ECOMPASS_ARDUINO_H
#define ECOMPASS_ARDUINO_H

#include "ecompass/status.h"
#include "ecompass/types.h"
#include "ecompass/frame.h"
#include "ecompass/mathf.h"
#include "ecompass/rng.h"
#include "ecompass/sim.h"
#include "ecompass/sensor.h"
#include "ecompass/motion.h"
#include "ecompass/compass.h"
#include "ecompass/magcal.h"
#include "ecompass/aided.h"
#include "ecompass/accelcal.h"
#include "ecompass/online.h"
#include "ecompass/hal.h"
#include "ecompass/motioncal.h"
#include "ecompass/harness.h"

#endif
