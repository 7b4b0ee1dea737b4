"""`python -m leggedrl.sim2sim`: the entry point of leggedrl/tools/sim2sim.py."""

from leggedrl.tools.sim2sim import main

if __name__ == "__main__":
    main()
