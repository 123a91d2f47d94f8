"""servonet's one table of Meca500 codes against mecademicpy's own (``MxRobotStatusCode``)."""

from mecademicpy.mx_robot_def import MxRobotStatusCode

from servonet.meca500_codes import Code

OURS = {name: value for name, value in vars(Code).items() if name.isupper()}


def test_every_code_mecademicpy_names_has_its_value():
    theirs = {name: getattr(MxRobotStatusCode, f"MX_ST_{name}", None) for name in OURS}
    compared = {name: int(code) for name, code in theirs.items() if code is not None}
    assert compared == {name: OURS[name] for name in compared}
    # The error codes the twin, the sim arm and the adapter raise or filter are among those compared.
    for name in ("NOT_ACTIVATED", "JOINT_OVER_LIMIT", "ALREADY_ERR", "SINGULARITY_ERR", "OUT_OF_REACH"):
        assert name in compared
    assert {"USER_ALREADY", "ERROR_MOTION", "RT_CART_VEL"} <= set(compared)


def test_codes_are_distinct_plain_ints():
    assert all(type(v) is int for v in OURS.values())
    assert len(set(OURS.values())) == len(OURS)
