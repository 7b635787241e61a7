# PPO for one AUV (N = 1), the on-policy baseline of Fig 6: ClipPPOLoss + GAE.
# lr, gamma, hidden and the minibatch from Table I, PPO's own values common defaults (all schema
# defaults, uwmarl/rl/config.py).
defaults:
  - algorithm_schema
  - _self_
name: ppo
n_agents: 1                  # single-AUV baseline
centralised_critic: false    # one AUV: nothing to centralise
grad_clip: 1.0               # PPO's common max gradient norm (the SAC family clips at 10)
