// Internal: Quanser Qube Servo 2 datasheet values shared by the disk and Furuta plants.
#ifndef SIM_QUBE_H
#define SIM_QUBE_H
namespace sim { namespace qube {
constexpr double Rm = 8.4;      // terminal resistance [Ω]
constexpr double kt = 0.042;    // torque constant [N·m/A]
constexpr double km = 0.042;    // back-EMF constant [V·s/rad]
constexpr double Jm = 4.0e-6;   // rotor inertia [kg·m²]
constexpr double mh = 0.0106;   // hub mass [kg]
constexpr double rh = 0.0111;   // hub radius [m]
constexpr double md = 0.053;    // inertia disk mass [kg]
constexpr double rd = 0.0248;   // inertia disk radius [m]
constexpr double mr = 0.095;    // rotary arm mass [kg]
constexpr double Lr = 0.085;    // rotary arm length [m]
constexpr double Dr = 0.0015;   // arm viscous damping [N·m·s/rad]
constexpr double mp = 0.024;    // pendulum mass [kg]
constexpr double Lp = 0.129;    // pendulum length [m]
constexpr double Dp = 0.0005;   // pendulum viscous damping [N·m·s/rad]
constexpr double rp = 0.0045;   // pendulum rod radius [m] (our choice; only its axial inertia)
constexpr double g = 9.81;      // [m/s²]
constexpr double v_amp = 15.0;  // the amplifier's range [V]: the plant's input limit (Quanser's own
                                // code clips at 15 V); the tasks' episodes use ±10 V (sim_task.h)
// Motor torque at voltage v and shaft rate w.
inline double motor_torque(double v, double w) { return kt * (v - km * w) / Rm; }
}}  // namespace sim::qube
#endif
