# @package _global_
# The from-scratch MASAC recipe, eighth version (README "Stage 2b", "The average of the last
# three snapshots"): recipe=scratch_v7 trained the same 150 epochs, bit for bit, deploying the
# uniform weight average of its snapshots of epochs 100, 125 and 150 (averaged.pt, the
# average uwmarl-average run=<run> first_epoch=100 writes) instead of the last checkpoint.
# Direct actions, no scripted tracker anywhere; every algorithm runs it. Each line is a
# difference from recipe=scratch_v7:
defaults:
  - scratch_v7
  - _self_
train:
  average_from: 100           # deploy the mean of snapshots/epoch_0100, _0125, _0150.pt
