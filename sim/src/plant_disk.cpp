// "disk": the Qube Servo 2 with its inertia disk: one body on a hinge about the vertical axis.
#include "plant_impl.h"
#include "qube.h"

namespace {
using namespace sim::qube;
// Hub and disk as uniform disks about their axis, plus the rotor (Jeq ≈ 2.09e-5 kg·m², the datasheet's).
constexpr double Jeq = Jm + 0.5 * mh * rh * rh + 0.5 * md * rd * rd;

const sim_param kParams[] = {
    {"Rm", Rm, "ohm"},   {"kt", kt, "N*m/A"},  {"km", km, "V*s/rad"}, {"Jm", Jm, "kg*m^2"},
    {"mh", mh, "kg"},    {"rh", rh, "m"},      {"md", md, "kg"},      {"rd", rd, "m"},
    {"Jeq", Jeq, "kg*m^2"}, {"v_amp", v_amp, "V"},
};

struct disk final : sim_plant {
    dBodyID body;
    dJointID hinge;
    sim::unwrapper th;

    disk() : sim_plant("disk", 2, 1, 1, 1) {
        substep_default = 2e-3;
        sigma[0] = 2e-4;  // N·m, 0.4 % of the stall torque at 10 V
        u_min[0] = -v_amp;
        u_max[0] = v_amp;
        dMass m;
        dMassSetZero(&m);
        const double Jt = 0.25 * md * rd * rd + 0.25 * mh * rh * rh;  // transverse, irrelevant
        dMassSetParameters(&m, md + mh, 0, 0, 0, Jt, Jt, Jeq, 0, 0, 0);
        body = dBodyCreate(world);
        dBodySetMass(body, &m);
        dBodySetPosition(body, 0, 0, 0);
        hinge = dJointCreateHinge(world, nullptr);
        dJointAttach(hinge, body, nullptr);
        dJointSetHingeAnchor(hinge, 0, 0, 0);
        dJointSetHingeAxis(hinge, 0, 0, 1);
    }
    void set_state(const double *x) override {
        dMatrix3 R;
        dRFromAxisAndAngle(R, 0, 0, 1, x[0]);
        dBodySetRotation(body, R);
        dBodySetPosition(body, 0, 0, 0);
        dBodySetLinearVel(body, 0, 0, 0);
        dBodySetAngularVel(body, 0, 0, x[1]);
        th.set(x[0], dJointGetHingeAngle(hinge));
    }
    void get_state(double *x) const override {
        x[0] = th.cont;
        x[1] = dJointGetHingeAngleRate(hinge);
    }
    void add_forces(const double *u, const double *w) override {
        dJointAddHingeTorque(hinge, motor_torque(u[0], dJointGetHingeAngleRate(hinge)) + w[0]);
    }
    void set_friction(const double *fc) override {
        dJointSetHingeParam(hinge, dParamVel, 0);
        dJointSetHingeParam(hinge, dParamFMax, fc[0]);
    }
    void after_substep() override { th.update(dJointGetHingeAngle(hinge)); }
    int params(const sim_param **out) const override {
        *out = kParams;
        return (int)(sizeof kParams / sizeof kParams[0]);
    }
};
}  // namespace

sim_plant *sim::make_disk() { return new disk(); }
