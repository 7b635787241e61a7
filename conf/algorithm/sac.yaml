# SAC for one AUV (N = 1), the single-agent baseline of Fig 6.
# Same Table I values and budget as masac (the schema defaults).
defaults:
  - algorithm_schema
  - _self_
name: sac
n_agents: 1                  # single-AUV baseline
centralised_critic: false    # one AUV: nothing to centralise
