# The evaluation suite (uwmarl/rl/suite.py): five scenarios held out from the training procedure,
# 24 episodes each; the dataclass holds every value (see SuiteConfig for how each is held out).
defaults:
  - suite_schema
  - _self_
