# @package terrain
# legged_gym's 'plane': an infinite flat ground, no curriculum, no height scan (48-d observation).
name: flat
kind: plane
curriculum: false
height_scan:
  enabled: false
