# @package _global_
# Table I, configuration #6: layout random, k_c 2, k_f +1, k_a -2, views [depth, dirt] (CleanNav).
defaults:
  - override /reward: paper
  - override /model: d3qni2
bump: end                 # the paper's: a training episode ends on its first contact
layout: {kind: random}
reward: {k_c: 2.0, k_f: 1.0, k_a: -2}
logger: {name: table1_6}
out: runs/table1_6
