# @package _global_
# Full budgets (the paper's settings). `profile=quick` shrinks them for smoke runs and CI.
