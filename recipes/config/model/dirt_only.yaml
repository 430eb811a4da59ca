# Table I configuration #8: the dirt view alone.
defaults:
  - qnet_schema
views: [dirt]
head: dueling
