recipe: omni
segments:
- stage: progress
  first: 1451
  last: 1549
  env_steps: 2433024
  wall_s: 486.9
- stage: quiet_stand
  first: 1550
  last: 1799
  env_steps: 6144000
  wall_s: 1429.5
- stage: stepping_stand
  first: 1800
  last: 1949
  env_steps: 3686400
  wall_s: 940.8
- stage: tuck
  first: 1950
  last: 2149
  env_steps: 4915200
  wall_s: 1178.6
- stage: stand_poses
  first: 2150
  last: 2299
  env_steps: 3686400
  wall_s: 825.9
- stage: stand_starts
  first: 2300
  last: 2549
  env_steps: 6144000
  wall_s: 1388.6
- stage: steady
  first: 2550
  last: 2749
  env_steps: 4915200
  wall_s: 1117.0
