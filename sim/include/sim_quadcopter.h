/* gaintune sim — quadcopter constants shared by the plant, the task and the tests (the common
 * parameter set of sim/README.md). Rotor i sits on the arm that makes the torque formulas hold:
 * rotor 1 at +y, 2 at −x, 3 at −y, 4 at +x (all at distance L), thrust T_i = k ω_i² along body z,
 * τ_φ = L k (ω1² − ω3²), τ_θ = L k (ω2² − ω4²), τ_ψ = b (ω1² − ω2² + ω3² − ω4²).
 * Input δω_i = ω_i − ω_hover, ω_i saturated to [0, SIM_QUAD_OMEGA_MAX].
 * Euler angles: R = Rz(ψ) Ry(θ) Rx(φ) (ZYX, body to world); ω is in the body frame.
 */
#ifndef SIM_QUADCOPTER_H
#define SIM_QUADCOPTER_H
#define SIM_QUAD_M 0.5           /* [kg] */
#define SIM_QUAD_L 0.25          /* arm [m] */
#define SIM_QUAD_K 3e-6          /* thrust coefficient [N/(rad/s)²] */
#define SIM_QUAD_B 1e-7          /* drag-torque coefficient [N·m/(rad/s)²] */
#define SIM_QUAD_IXX 5e-3        /* [kg·m²] */
#define SIM_QUAD_IYY 5e-3
#define SIM_QUAD_IZZ 1e-2
#define SIM_QUAD_G 9.81
#define SIM_QUAD_OMEGA_MAX 1000.0 /* rotor speed limit [rad/s] (our choice: thrust/weight 2.45) */
#endif
