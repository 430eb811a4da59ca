# The CleanNav reward, Eq. 5-10: k_c on approach, k_f per spot visited, k_a on retreat.
defaults:
  - paper_schema
name: paper
k_c: 2.0
k_f: 1.0
k_a: -1.0
collision: -10.0      # Eq. 6
