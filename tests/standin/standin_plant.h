/* Stand-in Qube hardware for tests: the ODE plant of sim/ behind the calls a real device takes
 * (libhil_standin.c: Quanser's HIL C API; spidev_shim.c: Linux spidev by LD_PRELOAD). Not a
 * simulator option: the rig under test cannot tell it from hardware, except by what these
 * stand-ins cannot do (docs/RIG.md lists it).
 * Set by the environment:
 *   GT_STANDIN_PLANT   disk (default) or furuta
 *   GT_STANDIN_START   upright (default; the disk at 0) or hanging (furuta pendulum down)
 *   GT_STANDIN_FAULT   amp_fault@N | stall_detected@N | stall_error@N (that status bit from
 *                      sample N on), module_id (SPI: the panel answers 778),
 *                      board_not_found (HIL: hil_open fails with QERR_BOARD_NOT_FOUND),
 *                      no_watchdog (HIL: the watchdog calls fail "not supported")
 *   GT_STANDIN_STATE   a file rewritten at every command: "amp=A volts=V samples=N leds=R,G,B"
 *                      (what the device is left with when its user dies)
 *   GT_STANDIN_SEED    the plant's noise seed (default 7)
 * The plant is created on first use, in the process that uses it. */
#ifndef GT_STANDIN_PLANT_H
#define GT_STANDIN_PLANT_H

#include <stdint.h>

typedef struct standin standin;

/* The process's stand-in (created on first call; NULL if the plant cannot be made). */
standin *standin_get(void);
/* Advance the plant by t seconds holding the current command. */
void standin_advance(standin *s, double t);
/* The Qube's readings now: encoder counts (arm, pendulum), the tachometer word of the SPI
 * frame and encoder-0 counts/s, the status bits (with the configured fault). */
void standin_read(standin *s, int32_t enc[2], uint32_t *tach_word, double *tach_cps,
                  uint32_t *status);
/* Counts one sample (for fault@N). */
void standin_sample(standin *s);
/* The command the device applies from now on; written to GT_STANDIN_STATE. */
void standin_command(standin *s, double volts, int amp, const double *led);
/* Encoder presets (the SPI reset frame / hil_set_encoder_counts): counts read from now on are
 * relative to the present position plus these values. */
void standin_preset(standin *s, int ch, int32_t counts);
/* GT_STANDIN_FAULT is `name` (without @N). */
int standin_fault_is(const char *name);

#endif
