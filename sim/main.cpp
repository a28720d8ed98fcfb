// armsim: the virtual plant. A Bullet multibody of the robot's URDF (sim/plant.h) behind one
// emulated MIT-mode drive per configured joint, on the controller's bus.
//
//   armsim --config robots/<name>/<name>.yaml [--bus URL] [--lockstep] [--lcm URL]
//          [--truth-decimation N] [--duration S] [--q0 a,b,...] [--watchdog-ms MS]
//          [--integrator rk4|euler]
//
// Free-running (default): the plant steps on its own clock at the config's rate_hz
// (clock_nanosleep TIMER_ABSTIME, CLOCK_MONOTONIC). Between steps it serves the bus: each
// command is stored and answered at once with the joint's current state, as real drives reply
// to every command. Waiting for the next tick is done inside bus_recv (its deadline is the
// tick), so a reply never waits for the tick; clock_nanosleep then lands exactly on it.
//
// Lockstep (--lockstep): no clock. The plant waits until every joint has received one normal
// command since the last step (one controller cycle), computes the drive torques, steps once
// and sends one reply per joint with the new state. ENTER/EXIT/ZERO are answered at once
// without stepping (the controller reads the initial pose that way). A run is deterministic.
//
// Each drive: ENTER enables it (zero torque until its first command), EXIT disables it, ZERO
// makes the current position its encoder zero. Its torque at each step is mit_drive_torque()
// of its last command and the joint state (in encoder coordinates); a disabled drive, one that
// has had no command yet, or one whose last command is older than the watchdog (100 ms default,
// free-running wall time; in lockstep, simulated time) applies zero torque. Replies go on the
// joint's reply_id, first byte = can_id & 0xFF, t = the torque the drive applied.
//
// Ground truth (armctl_sim_truth_t) goes to LCM channel ARMSIM_TRUTH every N steps.
// LCM URL: --lcm, else $LCM_DEFAULT_URL, else the config's telemetry lcm_url, else
// udpm://239.255.76.67:7667?ttl=0.

#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include <getopt.h>
#include <lcm/lcm.h>

extern "C" {
#include "armctl_sim_truth_t.h"
#include "bus.h"
#include "config.h"
#include "mit.h"
}

#include "plant.h"

namespace {

const char *const TRUTH_CHANNEL = "ARMSIM_TRUTH";
const char *const LCM_URL_DEFAULT = "udpm://239.255.76.67:7667?ttl=0";
const int EXIT_USAGE = 2;

volatile sig_atomic_t g_stop = 0;

void on_signal(int) { g_stop = 1; }

struct drive_emu {
    const joint_drive_cfg *cfg;     // can_id, reply_id, range
    bool     enabled;               // in motor mode
    bool     have_cmd;              // a command arrived since ENTER
    mit_cmd  cmd;                   // the last command
    double   zero_rad;              // encoder zero: reported p = q - zero_rad
    uint64_t last_cmd_ns;           // free-running: CLOCK_MONOTONIC of the last command
    uint64_t last_cmd_step;         // lockstep: plant step count at the last command
    bool     fresh;                 // lockstep: commanded since the last step
    double   tau_Nm;                // torque applied in the last step
};

struct sim {
    armctl_config cfg;
    plant   *pl = nullptr;
    bus     *b = nullptr;
    lcm_t   *lcm = nullptr;
    size_t   n = 0;
    bool     lockstep = false;
    uint32_t truth_decimation = 1;
    uint64_t watchdog_ns = 100000000ull;
    double   dt_s = 0.0;
    drive_emu drv[ARMCTL_MAX_JOINTS];
    double   q[ARMCTL_MAX_JOINTS], qd[ARMCTL_MAX_JOINTS], tau[ARMCTL_MAX_JOINTS];
    uint64_t cmds = 0, bad_frames = 0, overruns = 0, send_errors = 0;
    armctl_sim_truth_t truth;
};

void usage(FILE *f)
{
    fprintf(f,
            "usage: armsim --config robots/<name>/<name>.yaml [--bus URL] [--lockstep]\n"
            "              [--lcm URL] [--truth-decimation N] [--duration S] [--q0 a,b,...]\n"
            "              [--watchdog-ms MS] [--integrator rk4|euler]\n"
            "  --bus URL            udp:<group>:<port> or socketcan:<if> (default: the config's)\n"
            "  --lockstep           one physics step per controller cycle (deterministic)\n"
            "  --lcm URL            LCM URL for %s (default $LCM_DEFAULT_URL, config, %s)\n"
            "  --truth-decimation N publish ground truth every N steps (default 1)\n"
            "  --duration S         exit after S seconds of wall time\n"
            "  --q0 a,b,...         initial joint positions [rad] (default: first waypoint)\n"
            "  --watchdog-ms MS     a drive without commands for MS applies zero torque (100)\n"
            "  --integrator NAME    rk4 (default) or euler (Bullet's semi-implicit Euler)\n",
            TRUTH_CHANNEL, LCM_URL_DEFAULT);
}

bool parse_q0(const char *s, size_t n, double *q)
{
    size_t k = 0;
    const char *p = s;
    while (*p) {
        char *end = nullptr;
        errno = 0;
        double v = strtod(p, &end);
        if (end == p || errno != 0 || !std::isfinite(v) || k >= n) return false;
        q[k++] = v;
        p = end;
        if (*p == ',') p++;
        else if (*p != '\0') return false;
    }
    return k == n;
}

// The drive's view of joint i: position in encoder coordinates.
double drive_pos(const sim &s, size_t i) { return s.q[i] - s.drv[i].zero_rad; }

void send_reply(sim &s, size_t i)
{
    const drive_emu &d = s.drv[i];
    mit_reply rep;
    rep.drive_id = static_cast<uint8_t>(d.cfg->can_id & 0xFFu);
    rep.p_rad = drive_pos(s, i);
    rep.v_rad_s = s.qd[i];
    rep.t_Nm = d.tau_Nm;
    bus_frame f;
    memset(&f, 0, sizeof f);
    f.id = d.cfg->reply_id;
    f.extended = d.cfg->reply_id > 0x7FFu;
    f.len = MIT_REPLY_LEN;
    mit_encode_reply(&d.cfg->range, &rep, f.data);
    if (bus_send(s.b, &f) != 0) s.send_errors++;
}

// Drive torques for the coming step from each drive's command and the current state.
void drive_torques(sim &s, uint64_t now_ns)
{
    uint64_t step = plant_steps(s.pl);
    for (size_t i = 0; i < s.n; i++) {
        drive_emu &d = s.drv[i];
        bool alive;
        if (s.lockstep)
            alive = static_cast<double>(step - d.last_cmd_step) * s.dt_s * 1e9 <
                    static_cast<double>(s.watchdog_ns);
        else
            alive = now_ns - d.last_cmd_ns < s.watchdog_ns;
        d.tau_Nm = (d.enabled && d.have_cmd && (alive || s.watchdog_ns == 0))
                       ? mit_drive_torque(&d.cfg->range, &d.cmd, drive_pos(s, i), s.qd[i])
                       : 0.0;
        s.tau[i] = d.tau_Nm;
    }
}

void publish_truth(sim &s)
{
    if (!s.lcm || plant_steps(s.pl) % s.truth_decimation != 0) return;
    s.truth.step = static_cast<int64_t>(plant_steps(s.pl));
    s.truth.sim_t_s = static_cast<double>(plant_steps(s.pl)) * s.dt_s;
    s.truth.t_mono_ns = static_cast<int64_t>(bus_now_ns());
    armctl_sim_truth_t_publish(s.lcm, TRUTH_CHANNEL, &s.truth);
}

void do_step(sim &s)
{
    drive_torques(s, bus_now_ns());
    plant_step(s.pl, s.tau, nullptr);
    plant_get_state(s.pl, s.q, s.qd);
    publish_truth(s);
}

// Handles one received frame. Returns true when it was a normal command (lockstep counts it).
bool handle_frame(sim &s, const bus_frame &f, bool reply_now)
{
    if (f.error) return false;
    int j = config_joint_by_can_id(&s.cfg, f.id);
    if (j < 0) return false;                        // the bus filter should not let it in
    size_t i = static_cast<size_t>(j);
    drive_emu &d = s.drv[i];
    mit_cmd c;
    mit_special sp = MIT_SPECIAL_NONE;
    if (mit_decode_cmd(&d.cfg->range, f.data, f.len, &c, &sp) < 0) {
        s.bad_frames++;
        return false;
    }
    s.cmds++;
    switch (sp) {
    case MIT_SPECIAL_ENTER:
        d.enabled = true;
        d.have_cmd = false;
        d.tau_Nm = 0.0;
        send_reply(s, i);
        return false;
    case MIT_SPECIAL_EXIT:
        d.enabled = false;
        d.have_cmd = false;
        d.tau_Nm = 0.0;
        send_reply(s, i);
        return false;
    case MIT_SPECIAL_ZERO:
        d.zero_rad = s.q[i];
        send_reply(s, i);
        return false;
    case MIT_SPECIAL_NONE:
        break;
    }
    if (d.enabled) {
        d.cmd = c;
        d.have_cmd = true;
    }
    d.last_cmd_ns = bus_now_ns();
    d.last_cmd_step = plant_steps(s.pl);
    d.fresh = true;
    if (reply_now) send_reply(s, i);
    return true;
}

int run_free(sim &s, uint64_t end_ns)
{
    const uint64_t period_ns = 1000000000ull / s.cfg.rate_hz;
    uint64_t next = bus_now_ns() + period_ns;
    while (!g_stop) {
        for (;;) {                                   // serve the bus until the tick
            bus_frame f;
            int r = bus_recv(s.b, &f, next);
            if (r == 1) { handle_frame(s, f, true); continue; }
            if (r == 0) break;
            if (errno == EINTR) { if (g_stop) break; continue; }
            fprintf(stderr, "armsim: bus %s: receive failed: %s\n", bus_url(s.b),
                    strerror(errno));
            return 1;
        }
        if (g_stop) break;
        struct timespec ts = { static_cast<time_t>(next / 1000000000ull),
                               static_cast<long>(next % 1000000000ull) };
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
        }
        do_step(s);
        next += period_ns;
        uint64_t now = bus_now_ns();
        if (now > next + period_ns) {                // fell more than a period behind:
            s.overruns++;                            // skip, do not try to catch up
            next = now + period_ns;
        }
        if (end_ns && now >= end_ns) break;
    }
    return 0;
}

int run_lockstep(sim &s, uint64_t end_ns)
{
    while (!g_stop) {
        uint64_t now = bus_now_ns();
        if (end_ns && now >= end_ns) break;
        uint64_t deadline = now + 50000000ull;      // wake up to look at signals / duration
        if (end_ns && deadline > end_ns) deadline = end_ns;
        bus_frame f;
        int r = bus_recv(s.b, &f, deadline);
        if (r < 0) {
            if (errno == EINTR) continue;
            fprintf(stderr, "armsim: bus %s: receive failed: %s\n", bus_url(s.b),
                    strerror(errno));
            return 1;
        }
        if (r == 0 || !handle_frame(s, f, false)) continue;
        bool all = true;
        for (size_t i = 0; i < s.n; i++) all = all && s.drv[i].fresh;
        if (!all) continue;
        do_step(s);
        for (size_t i = 0; i < s.n; i++) {
            s.drv[i].fresh = false;
            send_reply(s, i);
        }
    }
    return 0;
}

}  // namespace

int main(int argc, char **argv)
{
    static sim s;                                    // large (config): not on the stack
    const char *config_path = nullptr, *bus_url_arg = nullptr, *lcm_url = nullptr;
    const char *q0_arg = nullptr;
    double duration_s = 0.0;
    long watchdog_ms = 100;
    plant_integrator integ = PLANT_INTEGRATOR_RK4;

    enum { OPT_CONFIG = 1, OPT_BUS, OPT_LOCKSTEP, OPT_LCM, OPT_DEC, OPT_DUR, OPT_Q0, OPT_WD,
           OPT_INTEG, OPT_HELP };
    static const struct option opts[] = {
        { "config", required_argument, nullptr, OPT_CONFIG },
        { "bus", required_argument, nullptr, OPT_BUS },
        { "lockstep", no_argument, nullptr, OPT_LOCKSTEP },
        { "lcm", required_argument, nullptr, OPT_LCM },
        { "truth-decimation", required_argument, nullptr, OPT_DEC },
        { "duration", required_argument, nullptr, OPT_DUR },
        { "q0", required_argument, nullptr, OPT_Q0 },
        { "watchdog-ms", required_argument, nullptr, OPT_WD },
        { "integrator", required_argument, nullptr, OPT_INTEG },
        { "help", no_argument, nullptr, OPT_HELP },
        { nullptr, 0, nullptr, 0 } };
    int o;
    while ((o = getopt_long(argc, argv, "", opts, nullptr)) != -1) {
        char *end = nullptr;
        switch (o) {
        case OPT_CONFIG: config_path = optarg; break;
        case OPT_BUS: bus_url_arg = optarg; break;
        case OPT_LOCKSTEP: s.lockstep = true; break;
        case OPT_LCM: lcm_url = optarg; break;
        case OPT_DEC: {
            long v = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || v < 1 || v > 1000000) {
                fprintf(stderr, "armsim: --truth-decimation '%s': need an integer >= 1\n", optarg);
                return EXIT_USAGE;
            }
            s.truth_decimation = static_cast<uint32_t>(v);
            break;
        }
        case OPT_DUR:
            duration_s = strtod(optarg, &end);
            if (*optarg == '\0' || *end != '\0' || !(duration_s > 0.0) || !std::isfinite(duration_s)) {
                fprintf(stderr, "armsim: --duration '%s': need seconds > 0\n", optarg);
                return EXIT_USAGE;
            }
            break;
        case OPT_Q0: q0_arg = optarg; break;
        case OPT_WD:
            watchdog_ms = strtol(optarg, &end, 10);
            if (*optarg == '\0' || *end != '\0' || watchdog_ms < 0 || watchdog_ms > 3600000) {
                fprintf(stderr, "armsim: --watchdog-ms '%s': need milliseconds >= 0 (0: off)\n",
                        optarg);
                return EXIT_USAGE;
            }
            break;
        case OPT_INTEG:
            if (strcmp(optarg, "rk4") == 0) integ = PLANT_INTEGRATOR_RK4;
            else if (strcmp(optarg, "euler") == 0) integ = PLANT_INTEGRATOR_SEMI_IMPLICIT_EULER;
            else {
                fprintf(stderr, "armsim: --integrator '%s': rk4 or euler\n", optarg);
                return EXIT_USAGE;
            }
            break;
        case OPT_HELP: usage(stdout); return 0;
        default: usage(stderr); return EXIT_USAGE;
        }
    }
    if (optind < argc || !config_path) {
        if (optind < argc) fprintf(stderr, "armsim: unexpected argument '%s'\n", argv[optind]);
        else fprintf(stderr, "armsim: --config is required\n");
        usage(stderr);
        return EXIT_USAGE;
    }
    s.watchdog_ns = static_cast<uint64_t>(watchdog_ms) * 1000000ull;

    char err[1024];
    if (config_load(config_path, &s.cfg, err, sizeof err) != 0) {
        fprintf(stderr, "armsim: %s\n", err);
        return EXIT_USAGE;
    }
    s.n = s.cfg.n_joints;
    s.dt_s = 1.0 / static_cast<double>(s.cfg.rate_hz);

    const char *names[ARMCTL_MAX_JOINTS];
    for (size_t i = 0; i < s.n; i++) names[i] = s.cfg.joints[i].name;
    plant_params pp;
    pp.gravity_m_s2 = s.cfg.gravity_m_s2;
    pp.dt_s = s.dt_s;
    pp.friction_band = 0.0;
    pp.integrator = integ;
    s.pl = plant_create(s.cfg.urdf_path, names, s.n, &pp, err, sizeof err);
    if (!s.pl) {
        fprintf(stderr, "armsim: %s (robot config %s)\n", err, config_path);
        return EXIT_USAGE;
    }

    double q0[ARMCTL_MAX_JOINTS] = {};
    if (q0_arg) {
        if (!parse_q0(q0_arg, s.n, q0)) {
            fprintf(stderr, "armsim: --q0 '%s': need %zu comma-separated finite numbers [rad]\n",
                    q0_arg, s.n);
            plant_destroy(s.pl);
            return EXIT_USAGE;
        }
    } else if (s.cfg.n_waypoints > 0) {
        for (size_t i = 0; i < s.n; i++) q0[i] = s.cfg.waypoints[0].q_rad[i];
    }
    plant_set_state(s.pl, q0, nullptr);
    plant_get_state(s.pl, s.q, s.qd);

    bus_filter filt;
    memset(&filt, 0, sizeof filt);
    for (size_t i = 0; i < s.n; i++) filt.ids[i] = s.cfg.joints[i].drive.can_id;
    filt.n_ids = s.n;
    filt.recv_own = false;
    const char *url = bus_url_arg ? bus_url_arg : s.cfg.bus_url;
    s.b = bus_open(url, &filt, err, sizeof err);
    if (!s.b) {
        fprintf(stderr, "armsim: %s\n", err);
        plant_destroy(s.pl);
        return EXIT_USAGE;
    }

    if (!lcm_url) lcm_url = getenv("LCM_DEFAULT_URL");
    if (!lcm_url || !*lcm_url) lcm_url = s.cfg.lcm_url[0] ? s.cfg.lcm_url : LCM_URL_DEFAULT;
    if (!lcm_url_is_local(lcm_url)) {
        fprintf(stderr, "armsim: LCM '%s' must keep ttl=0 so traffic stays on this host\n", lcm_url);
        return 2;
    }
    s.lcm = lcm_create(lcm_url);
    if (!s.lcm) {
        fprintf(stderr, "armsim: LCM '%s': lcm_create failed\n", lcm_url);
        bus_close(s.b);
        plant_destroy(s.pl);
        return EXIT_USAGE;
    }

    for (size_t i = 0; i < s.n; i++) {
        drive_emu &d = s.drv[i];
        memset(&d, 0, sizeof d);
        d.cfg = &s.cfg.joints[i].drive;
    }
    memset(&s.truth, 0, sizeof s.truth);
    s.truth.n = static_cast<int32_t>(s.n);
    s.truth.q_rad = s.q;
    s.truth.qd_rad_s = s.qd;
    s.truth.tau_applied_Nm = s.tau;
    s.truth.lockstep = s.lockstep ? 1 : 0;

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);                 // no SA_RESTART: waits return EINTR
    sigaction(SIGTERM, &sa, nullptr);

    fprintf(stderr, "armsim: %s: %zu joints, dt %g s, %s, %s, bus %s, truth on %s (%s)\n",
            s.cfg.robot_name, s.n, s.dt_s, s.lockstep ? "lockstep" : "free-running",
            integ == PLANT_INTEGRATOR_RK4 ? "rk4" : "semi-implicit Euler", bus_url(s.b),
            TRUTH_CHANNEL, lcm_url);

    uint64_t end_ns = duration_s > 0.0
                          ? bus_now_ns() + static_cast<uint64_t>(duration_s * 1e9)
                          : 0;
    int rc = s.lockstep ? run_lockstep(s, end_ns) : run_free(s, end_ns);

    fprintf(stderr, "armsim: steps=%" PRIu64 " sim_t_s=%.6f cmds=%" PRIu64 " bad_frames=%" PRIu64
            "\n", plant_steps(s.pl), static_cast<double>(plant_steps(s.pl)) * s.dt_s, s.cmds,
            s.bad_frames);
    if (s.overruns || s.send_errors)
        fprintf(stderr, "armsim: overruns=%" PRIu64 " send_errors=%" PRIu64 "\n", s.overruns,
                s.send_errors);
    lcm_destroy(s.lcm);
    bus_close(s.b);
    plant_destroy(s.pl);
    return rc;
}
