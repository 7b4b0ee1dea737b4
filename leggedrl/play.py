"""`python -m leggedrl.play`: the entry point of leggedrl/tools/play.py."""

from leggedrl.tools.play import main

if __name__ == "__main__":
    main()
