# @package _global_
# Table I, configuration #8: layout static, k_c 2, k_f +1, k_a -1, views [dirt] (dirt only).
defaults:
  - override /reward: paper
  - override /model: dirt_only
bump: end                 # the paper's: a training episode ends on its first contact
layout: {kind: static}
reward: {k_c: 2.0, k_f: 1.0, k_a: -1}
logger: {name: table1_8}
out: runs/table1_8
