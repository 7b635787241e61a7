# ISAC: MASAC with decentralised critics Q_i(o_i, a_i), the centralisation ablation.
# Same Table I values and budget as masac (the schema defaults).
defaults:
  - algorithm_schema
  - _self_
name: isac
centralised_critic: false    # the ablation: each critic sees only its own AUV
