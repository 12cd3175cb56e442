recipe: omni
segments:
- stage: in_place
  first: 0
  last: 499
  env_steps: 12288000
  wall_s: 2114.0
- stage: omni
  first: 500
  last: 999
  env_steps: 12288000
  wall_s: 3065.1
