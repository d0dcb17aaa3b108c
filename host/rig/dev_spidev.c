/* spidev:/dev/spidevB.C — the Qube Servo 2's SPI panel through Linux spidev (rig_dev.h):
 * SPI mode 2, 8 bits, 1 MHz, 17-byte full-duplex frames (fwi_qube.h), one
 * ioctl(SPI_IOC_MESSAGE(1)) per frame.
 * The one-frame command delay: a frame's reply is sampled while its command is shifted in, so
 * a single frame per tick would carry the previous tick's command. This device spends two
 * frames per tick instead: read() sends a frame that writes nothing (write mask 0) and takes
 * its reply as the sample; write() sends the command computed from that sample (motor, enable,
 * LEDs when they change). The command lands ≈ 2 × 136 µs + the compute after the sample, as on
 * the MCU, and the model identified from the log needs no extra tick of delay.
 * start: the reset frame (write mask 0x7F: encoders preset to 0, 0 V, amplifier off), the
 * module id checked (777), the reset frame again; stop and the guard: the reset frame. */
#include <errno.h>
#include <fcntl.h>
#include <linux/spi/spidev.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include "fwi_qube.h"
#include "rig/rig_dev.h"

#define SPIDEV_HZ 1000000u
#define SPIDEV_SUPPLY_V 24.0 /* duty 1000 = the 24 V supply (the panel's motor word) */

typedef struct dev_spi {
    rig_dev base;
    int fd;
    char path[128];
    rig_dev_options o;
    uint16_t led[3];
    int led_sent;
} dev_spi;

static int spi_setup(int fd, const char *path, char *err)
{
    uint8_t mode = SPI_MODE_2, bits = 8;
    uint32_t hz = SPIDEV_HZ;
    if (ioctl(fd, SPI_IOC_WR_MODE, &mode) < 0 || ioctl(fd, SPI_IOC_WR_BITS_PER_WORD, &bits) < 0 ||
        ioctl(fd, SPI_IOC_WR_MAX_SPEED_HZ, &hz) < 0) {
        rig_dev_err(err, "device spidev:%s: cannot set SPI mode 2, 8 bits, 1 MHz: %s", path,
                    strerror(errno));
        return -1;
    }
    return 0;
}

static int spi_open_fd(const char *path, char *err)
{
    const int fd = open(path, O_RDWR | O_CLOEXEC);
    if (fd < 0) {
        rig_dev_err(err, "device spidev:%s: %s (is SPI enabled, e.g. dtparam=spi=on on a "
                    "Raspberry Pi, and may this user open it: group spi?)", path, strerror(errno));
        return -1;
    }
    if (spi_setup(fd, path, err) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

static int xfer(int fd, const uint8_t *tx, uint8_t *rx)
{
    struct spi_ioc_transfer tr;
    memset(&tr, 0, sizeof tr);
    tr.tx_buf = (unsigned long)tx;
    tr.rx_buf = (unsigned long)rx;
    tr.len = FWI_QUBE_FRAME_LEN;
    tr.speed_hz = SPIDEV_HZ;
    tr.bits_per_word = 8;
    return ioctl(fd, SPI_IOC_MESSAGE(1), &tr) < 0 ? -1 : 0;
}

/* The reset frame: encoders preset to 0, motor word 0 (0 V, amplifier off), the LEDs red. */
static int send_reset(int fd, uint8_t *rx)
{
    fwi_qube_cmd c;
    memset(&c, 0, sizeof c);
    c.mode = 1;
    c.write_mask = 0x7F;
    c.led[0] = FWI_QUBE_LED_MAX;
    uint8_t tx[FWI_QUBE_FRAME_LEN];
    if (fwi_qube_pack(&c, tx, sizeof tx) < 0) return -1;
    return xfer(fd, tx, rx);
}

static int spi_open(const char *rest, const rig_dev_options *o, rig_dev **out, char *err)
{
    if (!rest[0] || strlen(rest) >= sizeof ((dev_spi *)0)->path) {
        rig_dev_err(err, "device spidev:%s: needs a path like spidev:/dev/spidev0.0", rest);
        return -1;
    }
    const int fd = spi_open_fd(rest, err);
    if (fd < 0) return -1;
    dev_spi *d = calloc(1, sizeof *d);
    if (!d) {
        close(fd);
        rig_dev_err(err, "out of memory");
        return -1;
    }
    d->fd = fd;
    strcpy(d->path, rest);
    d->o = *o;
    d->base.info.n_enc = o->n_enc;
    d->base.info.can_guard = 1;
    *out = &d->base;
    return 0;
}

static int spi_start(rig_dev *base, char *err)
{
    dev_spi *d = (dev_spi *)base;
    uint8_t rx[FWI_QUBE_FRAME_LEN];
    fwi_qube_status st;
    if (send_reset(d->fd, rx) != 0 || send_reset(d->fd, rx) != 0) {
        rig_dev_err(err, "device spidev:%s: SPI transfer failed: %s", d->path, strerror(errno));
        return -1;
    }
    const int rc = fwi_qube_unpack(rx, sizeof rx, &st);
    if (rc == FWI_E_MODULE) {
        rig_dev_err(err, "device spidev:%s: module id %u, not %d (the Qube Servo 2): check the "
                    "wiring, the chip select and that the Qube is powered", d->path,
                    (unsigned)st.module_id, FWI_QUBE_MODULE_ID);
        return -1;
    }
    if (rc != FWI_OK) {
        rig_dev_err(err, "device spidev:%s: the reply does not decode", d->path);
        return -1;
    }
    return 0;
}

static int spi_read(rig_dev *base, rig_dev_in *in, char *err)
{
    dev_spi *d = (dev_spi *)base;
    fwi_qube_cmd c;
    memset(&c, 0, sizeof c);
    c.mode = 1;  /* write mask 0: this frame changes nothing, its reply is the sample */
    uint8_t tx[FWI_QUBE_FRAME_LEN], rx[FWI_QUBE_FRAME_LEN];
    fwi_qube_status st;
    if (fwi_qube_pack(&c, tx, sizeof tx) < 0 || xfer(d->fd, tx, rx) != 0) {
        rig_dev_err(err, "SPI transfer failed: %s", strerror(errno));
        return -1;
    }
    const int rc = fwi_qube_unpack(rx, sizeof rx, &st);
    if (rc != FWI_OK) {
        rig_dev_err(err, "reply with module id %u (not %d): the panel stopped answering",
                    (unsigned)st.module_id, FWI_QUBE_MODULE_ID);
        return -1;
    }
    memset(in, 0, sizeof *in);
    in->enc[0] = st.enc[0];
    in->enc[1] = st.enc[1];
    in->tach_word = st.tach;
    in->tach_cps = fwi_qube_tach_counts_per_s(st.tach);
    in->status = st.status & 0x07u;
    return 0;
}

static int spi_write(rig_dev *base, const rig_dev_out *out, char *err)
{
    dev_spi *d = (dev_spi *)base;
    fwi_qube_cmd c;
    memset(&c, 0, sizeof c);
    c.mode = 1;
    c.write_mask = FWI_QUBE_W_MOTOR | FWI_QUBE_W_ENABLE;
    c.amp_enable = out->amp_enable != 0;
    c.duty = out->amp_enable
                 ? fwi_qube_volts_to_duty(rig_dev_clamp(out->volts, d->o.u_min, d->o.u_max),
                                          SPIDEV_SUPPLY_V)
                 : 0;
    uint16_t led[3];
    for (int i = 0; i < 3; i++) led[i] = (uint16_t)(rig_dev_clamp(out->led[i], 0, 1) * FWI_QUBE_LED_MAX);
    if (!d->led_sent || memcmp(led, d->led, sizeof led)) {
        c.write_mask |= FWI_QUBE_W_LED_R | FWI_QUBE_W_LED_G | FWI_QUBE_W_LED_B;
        memcpy(c.led, led, sizeof led);
        memcpy(d->led, led, sizeof led);
        d->led_sent = 1;
    }
    uint8_t tx[FWI_QUBE_FRAME_LEN], rx[FWI_QUBE_FRAME_LEN];
    if (fwi_qube_pack(&c, tx, sizeof tx) < 0 || xfer(d->fd, tx, rx) != 0) {
        rig_dev_err(err, "SPI transfer failed: %s", strerror(errno));
        return -1;
    }
    return 0;
}

static void spi_stop(rig_dev *base)
{
    dev_spi *d = (dev_spi *)base;
    uint8_t rx[FWI_QUBE_FRAME_LEN];
    (void)send_reset(d->fd, rx);
}

static void spi_close(rig_dev *base)
{
    dev_spi *d = (dev_spi *)base;
    if (!d) return;
    spi_stop(base);
    close(d->fd);
    free(d);
}

static int spi_guard_reset(const char *rest, const rig_dev_options *o, char *err)
{
    (void)o;
    const int fd = spi_open_fd(rest, err);
    if (fd < 0) return -1;
    uint8_t rx[FWI_QUBE_FRAME_LEN];
    const int rc = send_reset(fd, rx);
    if (rc != 0) rig_dev_err(err, "reset frame: %s", strerror(errno));
    close(fd);
    return rc;
}

const rig_dev_ops rig_dev_spidev_ops = {"spidev", spi_open,  spi_start, spi_read,      spi_write,
                                        NULL,     spi_stop, spi_close, spi_guard_reset};
