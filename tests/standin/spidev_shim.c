/* A stand-in for the Qube's SPI panel under Linux spidev, by LD_PRELOAD: open() of a path
 * starting with GT_STANDIN_SPIDEV (default "/dev/spidev9.") returns a descriptor of its own,
 * and ioctl() on it takes what gaintune-rig's spidev: device sends — SPI_IOC_WR_MODE (must be
 * SPI_MODE_2), SPI_IOC_WR_BITS_PER_WORD (8), SPI_IOC_WR_MAX_SPEED_HZ (<= 1 MHz) and
 * SPI_IOC_MESSAGE(1) with one 17-byte frame — and answers from the ODE plant
 * (standin_plant.h). The plant's clock is the frame count: each read frame (write mask 0,
 * the first of the rig's two frames a tick) advances it by GT_STANDIN_DT seconds (default
 * 0.01) holding the last motor command, as a hardware-clocked device would. A loop that stalls
 * is seen in the rig's own overrun and latency counts, not by this plant (GT_STANDIN_DT=wall
 * advances it by the wall-clock time between frames instead). A frame's write mask is honoured (motor, enable, LEDs, encoder presets);
 * the reply carries module id 777 (778 with GT_STANDIN_FAULT=module_id). Other paths and
 * descriptors go to the real calls. */
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/spi/spidev.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include "fwi_qube.h"
#include "standin_plant.h"

#define EXPORT __attribute__((visibility("default")))

static int g_fd[16];
static int g_nfd = 0;
static uint8_t g_mode = 0xFF;
static uint64_t g_last_ns = 0;

static int is_ours(int fd)
{
    for (int i = 0; i < g_nfd; i++)
        if (g_fd[i] == fd) return 1;
    return 0;
}

static int claims(const char *path)
{
    const char *pre = getenv("GT_STANDIN_SPIDEV");
    if (!pre) pre = "/dev/spidev9.";
    return path && !strncmp(path, pre, strlen(pre));
}

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

static int fake_open(void)
{
    int (*real_open)(const char *, int, ...) = dlsym(RTLD_NEXT, "open");
    const int fd = real_open("/dev/null", O_RDWR | O_CLOEXEC);
    if (fd >= 0 && g_nfd < 16) g_fd[g_nfd++] = fd;
    return fd;
}

EXPORT int open(const char *path, int flags, ...)
{
    if (claims(path)) return fake_open();
    va_list ap;
    va_start(ap, flags);
    const mode_t m = (mode_t)va_arg(ap, int);
    va_end(ap);
    int (*real_open)(const char *, int, ...) = dlsym(RTLD_NEXT, "open");
    return real_open(path, flags, m);
}

EXPORT int open64(const char *path, int flags, ...)
{
    if (claims(path)) return fake_open();
    va_list ap;
    va_start(ap, flags);
    const mode_t m = (mode_t)va_arg(ap, int);
    va_end(ap);
    int (*real_open)(const char *, int, ...) = dlsym(RTLD_NEXT, "open64");
    return real_open(path, flags, m);
}

EXPORT int close(int fd)
{
    for (int i = 0; i < g_nfd; i++)
        if (g_fd[i] == fd) g_fd[i] = g_fd[--g_nfd];
    int (*real_close)(int) = dlsym(RTLD_NEXT, "close");
    return real_close(fd);
}

static int frame(const uint8_t *tx, uint8_t *rx)
{
    standin *s = standin_get();
    if (!s) return -1;
    fwi_qube_cmd c;
    if (fwi_qube_unpack_cmd(tx, FWI_QUBE_FRAME_LEN, &c) != FWI_OK) return -1;
    const char *dt = getenv("GT_STANDIN_DT");
    if (dt && !strcmp(dt, "wall")) {
        const uint64_t now = mono_ns();
        if (g_last_ns) standin_advance(s, (double)(now - g_last_ns) * 1e-9);
        g_last_ns = now;
    } else if (c.mode == 1 && c.write_mask == 0) {
        standin_advance(s, dt ? atof(dt) : 0.01);
    }
    /* the reply is sampled as the command shifts in */
    fwi_qube_status st;
    memset(&st, 0, sizeof st);
    uint32_t status;
    double cps;
    standin_read(s, st.enc, &st.tach, &cps, &status);
    st.status = (uint8_t)status;
    st.module_id = standin_fault_is("module_id") ? 778 : FWI_QUBE_MODULE_ID;
    st.current_raw = 8190;
    if (fwi_qube_pack_status(&st, rx, FWI_QUBE_FRAME_LEN) < 0) return -1;
    standin_sample(s);
    if (c.mode != 1) return 0;
    static double volts = 0, led[3] = {0, 0, 0};
    static int amp = 0;
    if (c.write_mask & FWI_QUBE_W_ENC0) standin_preset(s, 0, c.enc_preset[0]);
    if (c.write_mask & FWI_QUBE_W_ENC1) standin_preset(s, 1, c.enc_preset[1]);
    if (c.write_mask & FWI_QUBE_W_MOTOR) volts = 24.0 * c.duty / 1000.0;
    if (c.write_mask & FWI_QUBE_W_ENABLE) amp = c.amp_enable;
    for (int i = 0; i < 3; i++)
        if (c.write_mask & (FWI_QUBE_W_LED_R << i)) led[i] = c.led[i] / (double)FWI_QUBE_LED_MAX;
    if (c.write_mask) standin_command(s, volts, amp, led);
    return 0;
}

EXPORT int ioctl(int fd, unsigned long req, ...)
{
    va_list ap;
    va_start(ap, req);
    void *arg = va_arg(ap, void *);
    va_end(ap);
    if (!is_ours(fd)) {
        int (*real_ioctl)(int, unsigned long, ...) = dlsym(RTLD_NEXT, "ioctl");
        return real_ioctl(fd, req, arg);
    }
    if (req == SPI_IOC_WR_MODE) {
        g_mode = *(uint8_t *)arg;
        return 0;
    }
    if (req == SPI_IOC_WR_BITS_PER_WORD) return *(uint8_t *)arg == 8 ? 0 : (errno = EINVAL, -1);
    if (req == SPI_IOC_WR_MAX_SPEED_HZ) return *(uint32_t *)arg <= 1000000u ? 0 : (errno = EINVAL, -1);
    if (req == SPI_IOC_MESSAGE(1)) {
        const struct spi_ioc_transfer *tr = arg;
        if (g_mode != SPI_MODE_2 || tr->len != FWI_QUBE_FRAME_LEN || !tr->tx_buf || !tr->rx_buf) {
            errno = EINVAL;
            return -1;
        }
        if (frame((const uint8_t *)(uintptr_t)tr->tx_buf, (uint8_t *)(uintptr_t)tr->rx_buf) != 0) {
            errno = EIO;
            return -1;
        }
        return (int)tr->len;
    }
    errno = ENOTTY;
    return -1;
}
