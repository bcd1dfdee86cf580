# @package _global_
# HICMS as archived: every reward and learner key at its default (today's behaviour)
