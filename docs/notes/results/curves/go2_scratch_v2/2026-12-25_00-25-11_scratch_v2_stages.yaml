recipe: omni
segments:
- stage: progress
  first: 1801
  last: 1999
  env_steps: 4890624
  wall_s: 931.0
- stage: quiet_stand
  first: 2000
  last: 2299
  env_steps: 7372800
  wall_s: 1512.3
- stage: stepping_stand
  first: 2300
  last: 2499
  env_steps: 4915200
  wall_s: 1076.2
- stage: tuck
  first: 2500
  last: 2699
  env_steps: 4915200
  wall_s: 1103.5
- stage: stand_poses
  first: 2700
  last: 2849
  env_steps: 3686400
  wall_s: 826.4
- stage: stand_starts
  first: 2850
  last: 3149
  env_steps: 7372800
  wall_s: 1786.0
- stage: steady
  first: 3150
  last: 3349
  env_steps: 4915200
  wall_s: 1285.6
