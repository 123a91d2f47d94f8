"""The Meca500's status and error codes: one table for the twin, the simulated arm and the adapter.

Values as mecademicpy 3.0.3 defines them (``mx_robot_def.MxRobotStatusCode``,
``MX_ST_<name>``; ``tests/test_meca500_codes.py`` compares the two). A :class:`~servonet.errors.RobotError`
carries one of the error codes (``RobotError.code``) whichever arm raised it.
"""

__all__ = ["Code"]


class Code:
    """Meca500 status codes (``MxRobotStatusCode`` in mecademicpy); 1xxx and 3005 are errors."""

    UNKNOWN_CMD = 1001
    SYNTAX_ERR = 1002
    ARG_ERR = 1003
    NOT_ACTIVATED = 1005
    NOT_HOMED = 1006
    JOINT_OVER_LIMIT = 1007
    ALREADY_ERR = 1011
    SINGULARITY_ERR = 1012
    OUT_OF_REACH = 1016
    MUST_BE_DEACTIVATED = 1026
    ACTIVATED = 2000
    ALREADY_ACTIVATED = 2001
    HOME_DONE = 2002
    HOME_ALREADY = 2003
    DEACTIVATED = 2004
    ERROR_RESET = 2005
    NO_ERROR_RESET = 2006
    STATUS_ROBOT = 2007
    GET_JOINTS = 2026
    GET_POSE = 2027
    PAUSE_MOTION = 2042
    RESUME_MOTION = 2043
    CLEAR_MOTION = 2044
    FW_VERSION_FULL = 2082
    GET_JOINT_LIMITS = 2090
    SET_JOINT_LIMITS = 2092
    SET_JOINT_LIMITS_CFG = 2093
    GET_JOINT_LIMITS_CFG = 2094
    ROBOT_SERIAL = 2083
    SYNC_CMD_QUEUE = 2097
    MONITORING_INTERVAL = 2116
    REAL_TIME_MONITORING = 2117
    RT_TARGET_JOINT_POS = 2200
    RT_TARGET_CART_POS = 2201
    RT_JOINT_POS = 2210
    RT_CART_POS = 2211
    RT_CART_VEL = 2214
    RT_CYCLE_END = 2230
    CONNECTED = 3000
    USER_ALREADY = 3001
    ERROR_MOTION = 3005
    CHECKPOINT_REACHED = 3030
    CHECKPOINT_DISCARDED = 3040
