recipe: omni
segments:
- stage: in_place
  first: 0
  last: 599
  env_steps: 14745600
  wall_s: 2882.1
- stage: omni
  first: 600
  last: 1099
  env_steps: 12288000
  wall_s: 2180.5
