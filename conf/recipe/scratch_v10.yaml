# @package _global_
# The from-scratch MASAC recipe, tenth version (README "Stage 2b", "A critic on its own
# observation"): recipe=scratch_v9 with the shared ego-ordered centralised critic reading AUV i's
# own observation and every AUV's action, Q_i(o_i, a_i, a_-i), instead of every observation and
# every action (eq 37's Q_i(x, a_1..a_N)); o_i already holds each team-mate's relative position,
# velocity and link. The actors are unchanged. Direct actions, no scripted tracker anywhere.
# Each line is a difference from recipe=scratch_v9:
defaults:
  - scratch_v9
  - _self_
algorithm:
  critic_mate_obs: false      # Q_i(o_i, a_1..a_N): no team-mate observation in the critic
