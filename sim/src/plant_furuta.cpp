// "furuta": the Qube Servo 2 rotary pendulum. Arm: a body on a vertical hinge; pendulum: a rod
// body on a hinge along the arm at its tip. Inertias as in Quanser's parameter files:
// the arm's inertia about the vertical axis is Jr = mr Lr²/12 (its centre of mass on the axis), the
// pendulum is a uniform rod pivoted at its end (COM at Lp/2, Jp = mp Lp²/12 about the COM). The
// rotor and hub (4.7e-6 kg·m², 2 % of the arm axis inertia) are left out to stay on Quanser's
// model, which the published linearisation (sim/README.md) follows.
#include <cmath>

#include "plant_impl.h"
#include "qube.h"

namespace {
using namespace sim::qube;
constexpr double Jr = mr * Lr * Lr / 12;
constexpr double Jp = mp * Lp * Lp / 12;
constexpr double Ja = 0.5 * mp * rp * rp;  // pendulum about its own long axis

const sim_param kParams[] = {
    {"Rm", Rm, "ohm"},    {"kt", kt, "N*m/A"},  {"km", km, "V*s/rad"}, {"mr", mr, "kg"},
    {"Lr", Lr, "m"},      {"Jr", Jr, "kg*m^2"}, {"Dr", Dr, "N*m*s/rad"}, {"mp", mp, "kg"},
    {"Lp", Lp, "m"},      {"Jp", Jp, "kg*m^2"}, {"Ja", Ja, "kg*m^2"},  {"Dp", Dp, "N*m*s/rad"},
    {"g", g, "m/s^2"},    {"v_amp", v_amp, "V"},
};

struct furuta final : sim_plant {
    dBodyID arm, pend;
    dJointID h_arm, h_pend;
    sim::unwrapper th, al;

    furuta() : sim_plant("furuta", 4, 1, 2, 2) {
        substep_default = 4e-3;
        sigma[0] = 2e-4;  // arm N·m (0.4 % of the 10 V stall torque)
        sigma[1] = 5e-5;  // pendulum N·m (0.3 % of its gravity torque at 90°)
        u_min[0] = -v_amp;
        u_max[0] = v_amp;
        dMass m;
        dMassSetZero(&m);
        dMassSetParameters(&m, mr, 0, 0, 0, 1e-3 * Jr, Jr, Jr, 0, 0, 0);
        arm = dBodyCreate(world);
        dBodySetMass(arm, &m);
        dMassSetZero(&m);
        dMassSetParameters(&m, mp, 0, 0, 0, Jp, Jp, Ja, 0, 0, 0);
        pend = dBodyCreate(world);
        dBodySetMass(pend, &m);
        // Joints are created in the zero pose: their reference angles are 0 there.
        dBodySetPosition(arm, 0, 0, 0);
        dBodySetPosition(pend, Lr, 0, 0.5 * Lp);
        h_arm = dJointCreateHinge(world, nullptr);
        dJointAttach(h_arm, arm, nullptr);
        dJointSetHingeAnchor(h_arm, 0, 0, 0);
        dJointSetHingeAxis(h_arm, 0, 0, 1);
        h_pend = dJointCreateHinge(world, nullptr);
        dJointAttach(h_pend, pend, arm);
        dJointSetHingeAnchor(h_pend, Lr, 0, 0);
        dJointSetHingeAxis(h_pend, 1, 0, 0);
    }
    void set_state(const double *x) override {
        const double c = std::cos(x[0]), s = std::sin(x[0]);
        dMatrix3 Ra, Rp, Rx;
        dRFromAxisAndAngle(Ra, 0, 0, 1, x[0]);
        dRFromAxisAndAngle(Rx, 1, 0, 0, x[1]);
        dMultiply0_333(Rp, Ra, Rx);
        dBodySetRotation(arm, Ra);
        dBodySetPosition(arm, 0, 0, 0);
        dBodySetLinearVel(arm, 0, 0, 0);
        dBodySetAngularVel(arm, 0, 0, x[2]);
        const double px = Lr * c, py = Lr * s;           // pivot
        const double l = 0.5 * Lp;
        const double dx = Rp[2] * l, dy = Rp[6] * l, dz = Rp[10] * l;  // pivot → COM
        const double wx = x[3] * c, wy = x[3] * s, wz = x[2];          // θ̇ z + α̇ x_arm
        dBodySetRotation(pend, Rp);
        dBodySetPosition(pend, px + dx, py + dy, dz);
        dBodySetAngularVel(pend, wx, wy, wz);
        // v = θ̇ z × pivot + ω × (COM − pivot)
        dBodySetLinearVel(pend, -x[2] * py + (wy * dz - wz * dy), x[2] * px + (wz * dx - wx * dz),
                          wx * dy - wy * dx);
        th.set(x[0], dJointGetHingeAngle(h_arm));
        al.set(x[1], dJointGetHingeAngle(h_pend));
    }
    void get_state(double *x) const override {
        x[0] = th.cont;
        x[1] = al.cont;
        x[2] = dJointGetHingeAngleRate(h_arm);
        x[3] = dJointGetHingeAngleRate(h_pend);
    }
    void add_forces(const double *u, const double *w) override {
        const double wa = dJointGetHingeAngleRate(h_arm), wp = dJointGetHingeAngleRate(h_pend);
        dJointAddHingeTorque(h_arm, motor_torque(u[0], wa) - Dr * wa + w[0]);
        dJointAddHingeTorque(h_pend, -Dp * wp + w[1]);
    }
    void set_friction(const double *fc) override {
        dJointSetHingeParam(h_arm, dParamVel, 0);
        dJointSetHingeParam(h_arm, dParamFMax, fc[0]);
        dJointSetHingeParam(h_pend, dParamVel, 0);
        dJointSetHingeParam(h_pend, dParamFMax, fc[1]);
    }
    void after_substep() override {
        th.update(dJointGetHingeAngle(h_arm));
        al.update(dJointGetHingeAngle(h_pend));
    }
    int params(const sim_param **out) const override {
        *out = kParams;
        return (int)(sizeof kParams / sizeof kParams[0]);
    }
};
}  // namespace

sim_plant *sim::make_furuta() { return new furuta(); }
