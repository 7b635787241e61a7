# Validation scenarios for checkpoint selection (uwmarl-select validation=suite): the kinds of the
# default suite whose target paths and layouts come from the seed (not the scripted Table I loop),
# on a suite seed of their own, so no reported suite episode is used to choose a checkpoint.
defaults:
  - suite_schema
  - _self_
name: validation
scenarios: [random_starts, evasive, layouts]
seed: 60000        # not the reported suite's 50000 (nor README's second stream set, 77777)
