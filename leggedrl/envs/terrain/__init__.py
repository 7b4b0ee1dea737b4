"""The ground the robots stand on: procedural terrain generation (the paper's five types x levels),
the MuJoCo heightfield ground with its curriculum, level parameters in physical units, pictures."""
