"""Step-response specs of a servo, as a user's CI runs them.

``pytest`` finds the ``assert_step_response`` fixture through the plugin
smtrack_blocks installs; a failing or undecidable spec fails the test with
a table of the specs and a PNG of the response in the test's tmp_path.
"""

import control as ct

import smtrack_blocks as sb

# the plant and a proportional controller: zeta = 0.5, wn = 2
SERVO = ct.feedback(ct.tf([4.0], [1.0, 2.0, 0.0]), name="servo")


def saturating_servo(u_max: float = 0.5):
    """The same servo with its force limited to ``u_max``."""
    plant = ct.ss(ct.tf([1.0], [1.0, 1.0, 0.0]), inputs="u[0]", outputs="y",
                  name="plant")
    gain = ct.ss([], [], [], [[4.0]], inputs="e", outputs="v", name="gain")
    error = ct.summing_junction(["r", "-y"], "e", name="error")
    return ct.interconnect(
        [error, gain, sb.actuator_saturation(1, u_max), plant],
        connections=[["gain.e", "error.e"], ["saturation.u[0]", "gain.v"],
                     ["plant.u[0]", "saturation.u_sat[0]"],
                     ["error.y", "plant.y"]],
        inplist=["error.r"], inputs="r", outlist=["plant.y"], outputs="y",
        name="saturating_servo")


def test_the_linear_servo_meets_its_specs(assert_step_response):
    assert_step_response(SERVO, overshoot=20, settling_time=5.0,
                         final_value=(1.0, 1e-3))


def test_the_saturating_servo_meets_its_specs(assert_step_response):
    assert_step_response(saturating_servo(), 20.0, overshoot=16,
                         rise_time=2.5, settling_time=8.0,
                         final_value=(1.0, 1e-3))
