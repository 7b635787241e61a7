# @package _global_
# Table I as written: no difference from the schema defaults.
