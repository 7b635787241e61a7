"""TensorDict keys shared by the env, the scripted tracker, the learners and the metrics.

Per-agent entries live under ``("agents", ...)`` with shape ``(..., N, ...)``::

    ("agents", "observation")        (..., N, D_obs)   input of actors and critics
    ("agents", "loc"), ("agents", "scale")  (..., N, 2)  TanhNormal parameters
    ("agents", "action")             (..., N, 2)       in the action box [-1, 1]
    ("agents", "action_log_prob")    (..., N)          log pi_i(a_i | o_i)
    ("agents", "state_action_value") (..., N, 1)       Q_i
    ("agents", "state_value")        (..., N, 1)       V_i (PPO)
    ("agents", "reward")             (..., N, 1)       r_i (eq 25)
    ("agents", "done" | "terminated")  (..., N, 1)     copies of the root flags
"""

OBS = ("agents", "observation")
LOC = ("agents", "loc")
SCALE = ("agents", "scale")
ACTION = ("agents", "action")
LOG_PROB = ("agents", "action_log_prob")
Q_VALUE = ("agents", "state_action_value")
V_VALUE = ("agents", "state_value")
REWARD = ("agents", "reward")
DONE = ("agents", "done")
TERMINATED = ("agents", "terminated")
